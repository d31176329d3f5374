"""How the nodes' DDS talks: on one host, or UDP only with fast loss repair.

A node loads the Fast DDS profile file named by FASTRTPS_DEFAULT_PROFILES_FILE (Fast DDS 3:
FASTDDS_DEFAULT_PROFILES_FILE) when its participant starts; `environment(transport)` is
what points every node at the bundled one:
- default, `fastdds_local.xml`: Fast DDS's own transports (shared memory on one host) and a
  50 ms heartbeat, so a node's writers are acknowledged within it when it drains them at exit
  (Fast DDS's default heartbeat, 3 s, made every run end with a wait of up to that).
  A profile file the user's environment already names is left in its place.
- udp, `fastdds_udp.xml`: UDPv4 only, and reliable writers and readers that repair a lost
  sample within milliseconds instead of at the next 3 s heartbeat.
Each file says why each value. The ROS QoS of `topics` still applies: rmw_fastrtps takes only
what ROS has no QoS for (transports, the reliable protocol's times) from the file, unless
RMW_FASTRTPS_USE_QOS_FROM_XML=1, which we leave unset. No ROS here.
"""

from __future__ import annotations

from pathlib import Path

PROFILES = {"default": Path(__file__).with_name("fastdds_local.xml"),
            "udp": Path(__file__).with_name("fastdds_udp.xml")}
TRANSPORTS = tuple(PROFILES)
PROFILE_VARIABLES = ("FASTRTPS_DEFAULT_PROFILES_FILE", "FASTDDS_DEFAULT_PROFILES_FILE")


def environment(transport: str, current: dict | None = None) -> dict[str, str]:
    """The variables a node's environment needs for `transport` (one of TRANSPORTS), given the
    environment it starts from (`current`: a default-transport node keeps a profile named there)."""
    if transport not in TRANSPORTS:
        raise ValueError(f"transport {transport!r}: one of {', '.join(TRANSPORTS)}")
    if transport == "default" and any((current or {}).get(name) for name in PROFILE_VARIABLES):
        return {}
    return dict.fromkeys(PROFILE_VARIABLES, str(PROFILES[transport]))
