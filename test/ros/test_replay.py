"""`trackvib replay`: recorded intervals kept (1 ms median) at rate 1 and scaled at rate 2,
/clock advancing with the bag's time, topics remapped."""
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

rclpy = pytest.importorskip("rclpy")
from rclpy.qos import QoSProfile, ReliabilityPolicy  # noqa: E402
from rosgraph_msgs.msg import Clock  # noqa: E402
from trackvib_msgs.msg import AccelerationBlock  # noqa: E402

from trackvib_ros.ros.suite import make_executor  # noqa: E402

BAG = Path(__file__).resolve().parents[2] / "bags" / "metro_tangent_corrugation"
BAG_T0 = 1_765_000_000  # s, first stamp of the bundled bag


@pytest.mark.parametrize("rate", [1.0, 2.0])
def test_replay_keeps_timing_and_publishes_clock(child_env, rate):
    ctx = rclpy.context.Context()
    rclpy.init(context=ctx, args=["t"])
    node = rclpy.create_node("replay_probe", context=ctx)
    arrivals, clocks = [], []
    node.create_subscription(AccelerationBlock, "/replayed/accel",
                             lambda m: arrivals.append(time.monotonic()),
                             QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE))
    node.create_subscription(Clock, "/clock", lambda m: clocks.append(m.clock.sec +
                                                                      m.clock.nanosec * 1e-9), 100)
    ex = make_executor("single", ctx)
    ex.add_node(node)
    proc = subprocess.Popen([sys.executable, "-m", "trackvib_ros.cli.main", "replay", str(BAG),
                             "--rate", str(rate), "--playback-until", "3.0", "--clock", "20",
                             "--delay", "1.0", "--remap",
                             "/trackvib/demo_station/accel:=/replayed/accel"], env=child_env)
    try:
        deadline = time.monotonic() + 30
        while proc.poll() is None and time.monotonic() < deadline:
            ex.spin_once(timeout_sec=0.005)
        for _ in range(50):
            ex.spin_once(timeout_sec=0.01)
    finally:
        proc.wait(timeout=10)
        ex.shutdown()
        node.destroy_node()
        ctx.try_shutdown()
    assert proc.returncode == 0
    assert len(arrivals) == 31                       # 0.0 .. 3.0 s of 0.1 s blocks
    gaps = np.diff(arrivals)
    assert abs(np.median(gaps) - 0.1 / rate) < 0.001
    assert clocks and clocks[0] >= BAG_T0 and clocks[-1] - clocks[0] >= 2.5
    assert all(b >= a for a, b in zip(clocks, clocks[1:]))
