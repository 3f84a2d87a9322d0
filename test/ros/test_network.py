"""Network scale, live: three station suites in separate processes, each fed by its own
publisher process, and the aggregator in this process, on one domain. The aggregator finds
the stations by topic name and keeps their last pass, corrugation risk, pad stiffness and
raised alerts; the summary is published (transient local) and on /diagnostics."""
import json
import math
import subprocess
import sys
import time

import pytest

rclpy = pytest.importorskip("rclpy")
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy  # noqa: E402
from trackvib_msgs.msg import NetworkSummary  # noqa: E402

from support.wait import LineReader, wait_until  # noqa: E402
from trackvib_ros.ros.network import NetworkNode  # noqa: E402
from trackvib_ros.ros.suite import make_executor  # noqa: E402

HELPER = "support.publish_passes"
BASE = {"speed_kmh": 60, "fs": 12800, "duration_s": 10, "block": 1280, "pause_s": 0.004}
STATIONS = {
    "km10": [{"corrugation_wavelength_m": 0.0, "seed": 1}] * 2,
    "km20": [{"corrugation_wavelength_m": 0.0, "seed": 2}] * 2,
    "km30": [{"corrugation_wavelength_m": 0.0, "seed": 3},
             {"corrugation_wavelength_m": 1 / 60, "corrugation_amplitude_m_s2": 40.0,
              "seed": 4}],
}


@pytest.mark.slow
def test_three_stations_and_one_aggregator(tmp_path, child_env):
    params = tmp_path / "p.yaml"
    params.write_text(json.dumps({"/**": {"ros__parameters": {
        "reliable": True, "queue_depth": 2000, "baseline_passes": 1, "hop_s": 1.0,
        "track": "metro-tangent-dtvi", "speed_m_s": 60 / 3.6}}}))
    suites = [subprocess.Popen([sys.executable, "-m", "trackvib_ros.cli.main", "run",
                                "--params", str(params), "--namespace", f"/trackvib/{st}"],
                               env=child_env, stdout=subprocess.PIPE,
                               stderr=subprocess.PIPE, text=True) for st in STATIONS]
    # both streams read in threads (a full pipe would stop a suite); stderr for the messages
    outs, errs = [LineReader(s.stdout) for s in suites], [LineReader(s.stderr) for s in suites]
    ctx = rclpy.context.Context()
    rclpy.init(context=ctx, args=["t"])
    from rclpy.parameter import Parameter
    agg = NetworkNode(context=ctx, parameter_overrides=[
        Parameter("summary_period_s", value=0.5), Parameter("discovery_period_s", value=0.5)])
    probe = rclpy.create_node("net_probe", context=ctx)
    got = []
    probe.create_subscription(NetworkSummary, "/network/summary", got.append, QoSProfile(
        depth=10, reliability=ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.TRANSIENT_LOCAL))
    ex = make_executor("single", ctx)
    ex.add_node(agg)
    ex.add_node(probe)
    pubs = []
    try:
        for out in outs:
            out.wait_for(r"^trackvib run: ready:", timeout_s=120)

        def subscribed():
            # the aggregator subscribed to the four output topics of every station and each
            # of its readers matched the station's writer; the publishers start (seconds of
            # imports and discovery) only then: each station sends two passes, and a pass-by
            # sent before the suite's volatile writer matched the reader is not the
            # aggregator's
            readers = [r for r in agg.subscriptions if r.topic_name in agg.subscribed]
            return len(agg.subscribed) >= 4 * len(STATIONS) and \
                len(readers) == len(agg.subscribed) and \
                all(r.get_publisher_count() >= 1 for r in readers)

        wait_until(lambda: ex.spin_once(timeout_sec=0.1) or subscribed(), 120,
                   what="the aggregator's readers of the four topics of every station, each "
                        "matched with the station's writer")
        pubs = [subprocess.Popen([sys.executable, "-m", HELPER, f"/trackvib/{st}/accel",
                                  json.dumps({**BASE, "passes": passes})], env=child_env)
                for st, passes in STATIONS.items()]

        def done():
            s = {x["station_id"]: x for x in agg.table.summaries()}
            return all(s.get(st, {}).get("passes", 0) >= 2 for st in STATIONS) and \
                math.isfinite(s["km30"]["corrugation_risk"]) and \
                any(a.startswith("corrugation_risk") for a in s["km30"]["active_alerts"])

        deadline = time.monotonic() + 150
        while time.monotonic() < deadline and not done():
            ex.spin_once(timeout_sec=0.1)
        end = time.monotonic() + 1.5
        while time.monotonic() < end:
            ex.spin_once(timeout_sec=0.05)
    finally:
        for p in pubs:
            # a publisher returns when every reader acknowledged every block; once the table
            # is complete (done) its data are in, and a helper still waiting for the last
            # acknowledgements after 60 s is the helper's, not the suites': stop it
            try:
                p.wait(timeout=60)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait(timeout=10)
        for s in suites:
            s.send_signal(2)
        for s in suites:
            s.wait(timeout=30)
        ex.shutdown()
        agg.destroy_node()
        probe.destroy_node()
        ctx.try_shutdown()
    table = {s["station_id"]: s for s in agg.table.summaries()}
    assert set(table) == set(STATIONS), "\n".join(e.text() for e in errs)
    for s in table.values():
        assert s["passes"] == 2 and s["last_pass_speed_m_s"] == pytest.approx(60 / 3.6, rel=0.05)
        assert s["pad_stiffness_n_m"] == pytest.approx(40.73e6, rel=0.1)
    assert any(a.startswith("corrugation_risk/") for a in table["km30"]["active_alerts"])
    assert table["km30"]["worst_severity"] >= 2
    assert not any(a.startswith("corrugation_risk/") for a in table["km10"]["active_alerts"])
    last = got[-1]
    assert {s.station_id for s in last.sites} == set(STATIONS)
    assert last.sites_with_warning + last.sites_with_alarm >= 1
