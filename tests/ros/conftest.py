"""The rclpy tests' guard: they start DDS, so they refuse to run where packets could leave the machine.

Loaded before any module here (``scripts/ros-ci-test`` runs them inside ``scripts/netns-run``); the
core suite never collects this folder (``norecursedirs`` in ``pyproject.toml``).
"""

import os
import socket

import pytest

IFACES = sorted(name for _, name in socket.if_nameindex())
if IFACES != ["lo"]:  # never start DDS where packets could leave the machine
    raise RuntimeError(f"ROS tests must run in a loopback-only network namespace; interfaces: {IFACES}")
assert os.environ.get("ROS_AUTOMATIC_DISCOVERY_RANGE") == "LOCALHOST"


@pytest.fixture
def harness(request):
    """The node (``policy: none`` unless the test's ``param`` says otherwise) and a probe node."""
    from harness import Harness  # rclpy is imported only by tests that have found it

    h = Harness(**getattr(request, "param", {}))
    yield h
    h.close()
