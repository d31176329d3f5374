"""A ROS domain with a participant on it is seen as busy, and the commands that launch graphs
one after another move to a free one (two graphs on one domain take each other's messages:
measured, a lockstep plant rejecting 1,220 commands of another run in 23 s)."""

import socket
import types

import pytest

from fowt_control.commands.common import graph_domain
from fowt_msgs_py.transport import domain_in_use, free_domain


def _hold_discovery_port(did: int) -> socket.socket:
    """A UDP socket on domain `did`'s discovery multicast port, 7400 + 250 did (RTPS, PB + DG d)."""
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    try:
        s.bind(("127.0.0.1", 7400 + 250 * did))
    except OSError:
        s.close()
        pytest.skip(f"the discovery port of domain {did} is taken by someone else")
    return s


@pytest.fixture
def busy_domain():
    did = next((d for d in range(200, 230) if not domain_in_use(d) and not domain_in_use(d + 1)), None)
    if did is None:
        pytest.skip("no two free neighbouring domains in 200-230")
    s = _hold_discovery_port(did)
    yield did
    s.close()


def test_a_bound_discovery_port_makes_the_domain_busy(busy_domain):
    assert domain_in_use(busy_domain)
    assert free_domain(busy_domain) == busy_domain + 1


def test_a_command_moves_its_graphs_off_a_busy_domain(busy_domain, monkeypatch, capsys):
    monkeypatch.setenv("ROS_DOMAIN_ID", str(busy_domain))
    assert graph_domain(types.SimpleNamespace(domain_id=None)) == busy_domain + 1
    assert f"ROS_DOMAIN_ID {busy_domain} has a DDS participant" in capsys.readouterr().err
    # a domain the user names is theirs to share
    assert graph_domain(types.SimpleNamespace(domain_id=busy_domain)) == busy_domain
