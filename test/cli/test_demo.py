"""The main job end to end: the bundled bag through the suite, alerts, output bag, report."""
import json
import subprocess
import sys

import pytest

from trackvib_ros.io.bags import read_messages


@pytest.mark.slow
def test_demo_on_the_bundled_bag(tmp_path, child_env):
    out = tmp_path / "demo"
    res = subprocess.run([sys.executable, "-m", "trackvib_ros.cli.main", "demo", "--out",
                          str(out)], capture_output=True, text=True, timeout=600, env=child_env)
    assert res.returncode == 0, res.stderr[-3000:]
    assert "ALARM" in res.stdout and "corrugation_risk" in res.stdout
    report = json.loads((out / "report.json").read_text())
    assert report["blocks"] == 500
    assert len(report["passes"]) == 5
    assert all(p["speed_km_h"] == pytest.approx(60, rel=0.05) for p in report["passes"])
    verdicts = {r["pass_id"]: r for r in report["corrugation_reports"]}
    for k in (4, 5):
        assert verdicts[k]["verdict"].startswith("corrugated")
        assert verdicts[k]["peaks"][0]["wavelength_mm"] == pytest.approx(1000 / 60, rel=0.05)
        assert verdicts[k]["peaks"][0]["nearest_resonance"] == "pinned_pinned"
    for k in (1, 2, 3):
        assert verdicts[k]["verdict"] == "baseline learning"
    kinds = {(a["kind"], a["severity"]) for a in report["alerts"]}
    assert ("corrugation_risk", "ALARM") in kinds and ("resonance", "WARNING") in kinds
    pad = next(p for p in report["model"]["parameters"]
               if p["name"] == "support.pad_stiffness_n_m")
    assert pad["value"] == pytest.approx(40.73e6, rel=0.05)
    recorded = list(read_messages(out / "suite_output"))
    topics = {m[0] for m in recorded}
    assert "/trackvib/demo_station/alerts" in topics and "/trackvib/demo_station/corrugation" in topics
    assert len(recorded) > 50
