"""Shared test set-up: an isolated ROS 2 domain on loopback for each test session."""
from __future__ import annotations

import os
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
REFDATA = ROOT.parent / "shared" / "refdata"

# Before rclpy is imported anywhere: a domain of our own (the pid picks one of 1-100 so two
# runs on one machine do not talk to each other), discovery on this host only, and field
# type checks on every message assignment.
os.environ.setdefault("ROS_DOMAIN_ID", str(1 + os.getpid() % 100))
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
os.environ["ROS_PYTHON_CHECK_FIELDS"] = "1"
os.environ.setdefault("RMW_IMPLEMENTATION", "rmw_fastrtps_cpp")


@pytest.fixture(scope="session")
def ros_context():
    """rclpy initialised once per test session (Jazzy: init, then try_shutdown)."""
    rclpy = pytest.importorskip("rclpy")
    context = rclpy.context.Context()
    rclpy.init(context=context)
    try:
        yield context
    finally:
        context.try_shutdown()


def python_env() -> dict:
    """Environment for child processes: same domain, same interpreter set-up."""
    env = dict(os.environ)
    # the repo (trackvib_ros) and test/ (the ``support`` package: helpers run as
    # ``python -m support.publish_passes``)
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT), str(ROOT / "test"),
                                         env.get("PYTHONPATH", "")]).rstrip(os.pathsep)
    return env


@pytest.fixture
def child_env():
    return python_env()


@pytest.fixture(scope="session")
def python_exe():
    return sys.executable


@pytest.fixture(scope="session")
def refdata():
    if not REFDATA.is_dir():
        pytest.skip(f"reference data not found at {REFDATA}")
    return REFDATA
