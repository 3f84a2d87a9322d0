"""The bundled Fast DDS profile (ros.transport): set unless the user configured Fast DDS,
in effect in the trackvib processes, and those processes still talk to plain ones."""
import json
import os
import subprocess
import sys

import pytest

from trackvib_ros.ros.transport import PROFILE_VARIABLE, USER_SETTINGS, default_profile, use_default_profile

rclpy = pytest.importorskip("rclpy")
from rclpy.qos import QoSProfile, ReliabilityPolicy  # noqa: E402
from trackvib_msgs.msg import AccelerationBlock  # noqa: E402

from support.fastdds import segment_sizes  # noqa: E402
from support.publish_blocks import make_blocks  # noqa: E402
from support.wait import LineReader, wait_until  # noqa: E402
from trackvib_ros.io.messages import BlockDecoder  # noqa: E402

MIB = 1024 * 1024


def plain(env: dict) -> dict:
    """``env`` without any Fast DDS setting (a process as the user starts it)."""
    return {k: v for k, v in env.items() if k not in USER_SETTINGS}


def test_the_profile_is_set_only_where_the_user_set_nothing(tmp_path):
    env = {}
    assert use_default_profile(env, tmp_path) == default_profile()
    assert env == {PROFILE_VARIABLE: str(default_profile())}
    for name in USER_SETTINGS:
        env = {name: "theirs"}
        assert use_default_profile(env, tmp_path) is None and env == {name: "theirs"}
    env = {"RMW_IMPLEMENTATION": "rmw_cyclonedds_cpp"}
    assert use_default_profile(env, tmp_path) is None and PROFILE_VARIABLE not in env
    env = {"RMW_IMPLEMENTATION": "rmw_fastrtps_cpp"}
    assert use_default_profile(env, tmp_path) == default_profile()
    (tmp_path / "DEFAULT_FASTRTPS_PROFILES.xml").write_text("<profiles/>")
    env = {}
    assert use_default_profile(env, tmp_path) is None and env == {}


# the segment this process writes into, after the first node (Fast DDS reads its profiles
# when rclpy creates the participant, with the first node)
PROBE = """
import json, os, sys
import rclpy
from trackvib_ros.ros.suite import init_rclpy
from support.fastdds import segment_sizes
init_rclpy(["probe"])
node = rclpy.create_node("segment_probe")
print(json.dumps(segment_sizes(os.getpid())))
node.destroy_node()
rclpy.try_shutdown()
"""

USER_PROFILE = """<?xml version="1.0" encoding="UTF-8"?>
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <transport_descriptors><transport_descriptor>
    <transport_id>user_shm</transport_id><type>SHM</type><segment_size>2097152</segment_size>
  </transport_descriptor></transport_descriptors>
  <participant profile_name="user" is_default_profile="true"><rtps>
    <userTransports><transport_id>user_shm</transport_id></userTransports>
    <useBuiltinTransports>false</useBuiltinTransports>
  </rtps></participant>
</profiles>
"""


@pytest.mark.ros
@pytest.mark.process
def test_the_profile_is_in_effect_and_the_users_setting_wins(tmp_path, child_env):
    def segments(**extra) -> list[int]:
        out = subprocess.run([sys.executable, "-c", PROBE], env={**plain(child_env), **extra},
                             capture_output=True, text=True, timeout=120, cwd=tmp_path)
        assert out.returncode == 0, out.stderr
        return json.loads(out.stdout.splitlines()[-1])

    # Fast DDS took the bundled profile: an 8 MB segment (Jazzy's rmw adds its own 512 KB
    # one under ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST)
    assert max(segments()) >= 8 * MIB
    # the user's choices stand: Fast DDS's defaults, or the user's own profile (2 MB)
    assert max(segments(FASTDDS_BUILTIN_TRANSPORTS="DEFAULT")) < MIB
    user = tmp_path / "user.xml"
    user.write_text(USER_PROFILE)
    assert 2 * MIB <= max(segments(**{PROFILE_VARIABLE: str(user)})) < 3 * MIB


@pytest.mark.ros
@pytest.mark.process
def test_the_suite_with_its_profile_talks_to_plain_processes(tmp_path, child_env, ros_context):
    """A plain publisher process -> the suite (its profile) -> this plain process: 327 KB
    blocks (64 ch x 1280 samples, fragmented) arrive whole, bit for bit."""
    if PROFILE_VARIABLE in os.environ:
        pytest.skip(f"this process was started with {PROFILE_VARIABLE} set: it is not plain")
    ns, n_blocks, n_ch, n, seed = "/trackvib/profile", 16, 64, 1280, 5
    params = tmp_path / "p.yaml"
    params.write_text(json.dumps({"/**": {"ros__parameters": {"reliable": True}}}))
    env = plain(child_env)
    node = rclpy.create_node("plain_receiver", context=ros_context)
    decode, got = BlockDecoder(), {}
    blocks = node.create_subscription(AccelerationBlock, f"{ns}/blocks",
                                      lambda raw: got.setdefault((b := decode(raw)).sequence,
                                                                 b),
                                      QoSProfile(depth=64,
                                                 reliability=ReliabilityPolicy.RELIABLE),
                                      raw=True)
    executor = rclpy.executors.SingleThreadedExecutor(context=ros_context)
    executor.add_node(node)
    suite = subprocess.Popen([sys.executable, "-m", "trackvib_ros.cli.main", "run", "--params",
                              str(params), "--namespace", ns], env=env,
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    err = LineReader(suite.stderr)
    publisher = None
    try:
        LineReader(suite.stdout).wait_for(r"^trackvib run: ready:", timeout_s=120)
        assert max(segment_sizes(suite.pid)) >= 8 * MIB       # the suite took its profile
        assert max(segment_sizes(os.getpid())) < MIB           # this process did not
        # the suite's blocks publisher and this reader matched before any block goes in (a
        # volatile topic: a block published before the match is not this reader's; the
        # publisher below waits only for the suite's accel subscription; without this wait 3
        # of 31 runs alone got none back)
        wait_until(lambda: executor.spin_once(timeout_sec=0.05) or blocks.get_publisher_count(),
                   60, what="the suite's blocks publisher matched with this reader")
        publisher = subprocess.Popen([sys.executable, "-m", "support.publish_blocks",
                                      f"{ns}/accel", str(n_blocks), str(n_ch), str(n),
                                      str(seed)], env=env)
        wait_until(lambda: executor.spin_once(timeout_sec=0.05) or len(got) == n_blocks,
                   120, what=f"{n_blocks} blocks back from the suite (got {len(got)})")
        assert publisher.wait(timeout=60) == 0
    finally:
        if publisher is not None and publisher.poll() is None:
            publisher.kill()
        suite.send_signal(2)
        try:
            suite.wait(timeout=60)
        except subprocess.TimeoutExpired:
            suite.kill()
        executor.shutdown()
        node.destroy_node()
    want = make_blocks(n_blocks, n_ch, n, seed)
    assert sorted(got) == list(range(n_blocks)), err.text()
    for k, block in got.items():
        assert block.samples.tobytes() == want[k].samples.tobytes()
