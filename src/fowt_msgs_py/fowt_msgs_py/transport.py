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

import fcntl
import os
from pathlib import Path

PROFILES = {"default": Path(__file__).with_name("fastdds_local.xml"),
            "udp": Path(__file__).with_name("fastdds_udp.xml")}
TRANSPORTS = tuple(PROFILES)
PROFILE_VARIABLES = ("FASTRTPS_DEFAULT_PROFILES_FILE", "FASTDDS_DEFAULT_PROFILES_FILE")
MAX_DOMAIN_ID = 232            # Fast DDS maps domain ids to UDP ports; above 232 they overflow


def environment(transport: str, current: dict | None = None) -> dict[str, str]:
    """The variables a node's environment needs for `transport` (one of TRANSPORTS), given the
    environment it starts from (`current`: a default-transport node keeps a profile named there)."""
    if transport not in TRANSPORTS:
        raise ValueError(f"transport {transport!r}: one of {', '.join(TRANSPORTS)}")
    if transport == "default" and any((current or {}).get(name) for name in PROFILE_VARIABLES):
        return {}
    return dict.fromkeys(PROFILE_VARIABLES, str(PROFILES[transport]))


def domain_in_use(did: int) -> bool:
    """A DDS participant is on ROS domain `did` on this host: a UDP port of the domain's RTPS
    range (7400 + 250 * did, 250 ports: discovery and every participant's unicast ports,
    the same for every DDS vendor) is bound, or a Fast DDS shared-memory port of that range
    is locked by a live process (a participant with shared memory only). Linux only (procfs);
    elsewhere it sees only what it can read."""
    ports = range(7400 + 250 * did, 7650 + 250 * did)
    for table in ("/proc/net/udp", "/proc/net/udp6"):
        try:
            rows = Path(table).read_text().splitlines()[1:]
        except OSError:
            continue
        if any(int(row.split()[1].rsplit(":", 1)[1], 16) in ports for row in rows):
            return True
    try:
        names = os.listdir("/dev/shm")
    except OSError:
        names = []
    for name in names:
        port = name[len("fastrtps_port"):-len("_el")]
        if not (name.startswith("fastrtps_port") and name.endswith("_el") and port.isdigit()
                and int(port) in ports):
            continue
        try:
            fd = os.open(f"/dev/shm/{name}", os.O_RDONLY)
        except OSError:
            continue
        try:
            fcntl.flock(fd, fcntl.LOCK_SH | fcntl.LOCK_NB)   # its owner holds it exclusively
        except OSError:
            return True
        finally:
            os.close(fd)
    return False


def free_domain(start: int, last: int = MAX_DOMAIN_ID) -> int:
    """The first ROS domain from `start` on that no participant on this host is on: a second
    graph on a busy domain mixes its topics with the first's (a lockstep plant then takes the
    other graph's commands). Two callers at the same instant can still pick the same id."""
    for did in range(start, last + 1):
        if not domain_in_use(did):
            return did
    raise RuntimeError(f"every ROS domain {start}-{last} has a participant on this host")
