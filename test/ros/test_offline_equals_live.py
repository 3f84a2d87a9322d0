"""The same blocks analysed live (publisher and suite in separate processes) and offline
(recorded to a bag, replayed through the suite by `trackvib demo BAG`) give the same alerts."""
import json
import subprocess
import sys

import pytest

pytest.importorskip("rclpy")
from support.publish_passes import blocks  # noqa: E402
from support.suite_run import SPEC, run_suite  # noqa: E402

from trackvib_ros.io.bags import write_blocks  # noqa: E402

SEV = {0: "OK", 1: "INFO", 2: "WARNING", 3: "ALARM"}


@pytest.mark.slow
def test_offline_replay_gives_the_live_alerts(tmp_path, child_env):
    live, _ = run_suite(tmp_path, child_env, SPEC, until=lambda g: len(g["reports"]) >= 3)
    live_alerts = [(a.kind, SEV[a.severity], a.source, a.pass_id, a.reason)
                   for a in live["alerts"]]
    bag = tmp_path / "recorded"
    write_blocks(bag, "/trackvib/test/accel", blocks(SPEC))
    extra = tmp_path / "same_params.yaml"
    extra.write_text(json.dumps({"/**": {"ros__parameters": {"baseline_passes": 2}}}))
    out = tmp_path / "offline"
    res = subprocess.run([sys.executable, "-m", "trackvib_ros.cli.main", "demo", str(bag),
                          "--out", str(out), "--params", str(extra)], capture_output=True,
                         text=True, timeout=600, env=child_env)
    assert res.returncode == 0, res.stderr[-2000:]
    report = json.loads((out / "report.json").read_text())
    offline_alerts = [(a["kind"], a["severity"], a["source"], a["pass_id"], a["reason"])
                      for a in report["live"]["alerts"]]
    assert report["live_equals_offline"], report["differences"]
    assert live_alerts and offline_alerts == live_alerts
