"""A node restart inside a running suite: the ingest node is destroyed between two passes
and a new one takes its place while the publisher goes on. Expected: the first pass is
analysed before, the last pass after the restart; no sensor-fault alert is raised by the
restart itself; the blocks published while no ingest existed are simply not analysed."""
import json
import subprocess
import sys
import time
from pathlib import Path

import pytest

rclpy = pytest.importorskip("rclpy")
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy  # noqa: E402
from trackvib_msgs.msg import Alert, PassBy  # noqa: E402

from trackvib_ros.ros.ingest import IngestNode  # noqa: E402
from trackvib_ros.ros.suite import make_executor, make_suite  # noqa: E402

HELPER = Path(__file__).parent / "helpers" / "publish_passes.py"
NS = "/trackvib/restart"
SPEC = {"speed_kmh": 60, "fs": 12800, "duration_s": 10, "block": 1280, "pause_s": 0.02,
        "passes": [{"corrugation_wavelength_m": 0.0, "seed": 1},
                   {"corrugation_wavelength_m": 0.0, "seed": 2},
                   {"corrugation_wavelength_m": 0.0, "seed": 3}]}


@pytest.mark.slow
def test_ingest_restart_between_passes(tmp_path, child_env):
    cfg = {"reliable": True, "queue_depth": 2000, "station_id": "restart_station",
           "hop_s": 1.0}
    pfile = tmp_path / "params.yaml"
    pfile.write_text(json.dumps({"/**": {"ros__parameters": cfg}}))
    ctx = rclpy.context.Context()
    rclpy.init(context=ctx, args=["t", "--ros-args", "--params-file", str(pfile)])
    nodes = make_suite(NS, context=ctx)
    probe = rclpy.create_node("restart_probe", context=ctx)
    passes, alerts = [], []
    probe.create_subscription(PassBy, f"{NS}/passby", passes.append,
                              QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE))
    probe.create_subscription(Alert, f"{NS}/alerts", alerts.append, QoSProfile(
        depth=100, reliability=ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.TRANSIENT_LOCAL))
    ex = make_executor("single", ctx)
    for n in [*nodes, probe]:
        ex.add_node(n)
    proc = subprocess.Popen([sys.executable, str(HELPER), f"{NS}/accel", json.dumps(SPEC)],
                            env=child_env)
    restarted = None
    try:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and proc.poll() is None:
            ex.spin_once(timeout_sec=0.02)
            if passes and restarted is None:            # first pass done: restart ingest
                old = nodes[0]
                ex.remove_node(old)
                old.destroy_node()
                for _ in range(25):                     # 0.5 s without an ingest node
                    time.sleep(0.02)
                new = IngestNode(namespace=NS, context=ctx)
                ex.add_node(new)
                nodes[0] = restarted = new
        end = time.monotonic() + 3.0
        while time.monotonic() < end:
            ex.spin_once(timeout_sec=0.05)
    finally:
        proc.wait(timeout=60)
        ex.shutdown()
        for n in [*nodes, probe]:
            n.destroy_node()
        ctx.try_shutdown()
    assert restarted is not None and restarted.blocks_out > 0
    assert len(passes) >= 2                      # before and after the restart
    assert passes[-1].end.sec > passes[0].end.sec
    faults = [a for a in alerts if a.kind == "sensor_fault" and a.severity > 0]
    assert not faults, [(a.source, a.condition, a.reason) for a in faults]
