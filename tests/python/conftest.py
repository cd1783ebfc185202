"""pytest setup: the DDS tests run only inside the private network namespace of tests/run.sh.

A test that opens no DDS socket says so with ``@pytest.mark.no_dds`` (or ``pytestmark``) and runs
everywhere. The ``peer`` fixture (an rclpy peer on a domain of its own) is shared by the modules.
"""

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))

from wagon_testlib import Rclpy, inside_private_netns, new_domain


def pytest_configure(config):
    config.addinivalue_line("markers", "no_dds: opens no DDS socket, so it runs outside the private network namespace")


def pytest_collection_modifyitems(config, items):
    if inside_private_netns():
        return
    skip = pytest.mark.skip(
        reason="opens DDS: runs only inside the private network namespace of tests/run.sh "
        "(WAGON_NETNS=1, loopback only)"
    )
    for item in items:
        if item.get_closest_marker("no_dds") is None:
            item.add_marker(skip)


@pytest.fixture
def peer():
    """An rclpy context and node (wagon_testlib.Rclpy) on a new domain, ``peer.domain``."""
    domain = new_domain()
    p = Rclpy(domain)
    p.domain = domain
    yield p
    p.close()
