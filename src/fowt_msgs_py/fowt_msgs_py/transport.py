"""How the nodes' DDS talks: this host's default, or UDP only with fast loss repair.

`environment("udp")` is what makes every node load `fastdds_udp.xml` (Fast DDS reads the file
named by FASTRTPS_DEFAULT_PROFILES_FILE, Fast DDS 3 by FASTDDS_DEFAULT_PROFILES_FILE, when a
participant starts): UDPv4 only, and reliable writers and readers that repair a lost sample
within milliseconds instead of at the next 3 s heartbeat (the file says why each value).
The ROS QoS of `topics` still applies: rmw_fastrtps takes only what ROS has no QoS for
(transports, the reliable protocol's times) from the file, unless
RMW_FASTRTPS_USE_QOS_FROM_XML=1, which we leave unset. No ROS here.
"""

from __future__ import annotations

from pathlib import Path

PROFILE = Path(__file__).with_name("fastdds_udp.xml")
TRANSPORTS = ("default", "udp")      # default: Fast DDS's own (shared memory + UDP on one host)
PROFILE_VARIABLES = ("FASTRTPS_DEFAULT_PROFILES_FILE", "FASTDDS_DEFAULT_PROFILES_FILE")


def environment(transport: str) -> dict[str, str]:
    """The variables a node's environment needs for `transport` (one of TRANSPORTS)."""
    if transport not in TRANSPORTS:
        raise ValueError(f"transport {transport!r}: one of {', '.join(TRANSPORTS)}")
    if transport == "default":
        return {}
    return dict.fromkeys(PROFILE_VARIABLES, str(PROFILE))
