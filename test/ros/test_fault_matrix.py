"""Fault injection across processes: every fault of support/fault_plan.py is sent to the live
suite in one scripted stream (a publisher process that dies half-way and a second one that
takes over). For each fault: the expected sensor alert is raised at the faulty message, the
healthy rail channel keeps flowing, nothing crashes, and the ingest counters on /diagnostics
count the rejection. The observed outcomes are written to docs/fault_table.md, which
docs/robustness.md quotes (test_the_docs_quote_the_fault_table keeps them equal)."""
import time
from pathlib import Path

import pytest

rclpy = pytest.importorskip("rclpy")
from diagnostic_msgs.msg import DiagnosticArray  # noqa: E402
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy  # noqa: E402
from trackvib_msgs.msg import AccelerationBlock, Alert  # noqa: E402

from support.fault_plan import FAULTS, STATION, fault_stamps  # noqa: E402
from support.graph import published, suite_graph  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
TABLE = ROOT / "docs" / "fault_table.md"
NS = "/trackvib/fault_station"


def stamp(msg) -> int:
    return msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec


@pytest.mark.slow
def test_fault_matrix(tmp_path, child_env):
    cfg = {"reliable": True, "queue_depth": 2000, "station_id": STATION, "hop_s": 1.0,
           "diagnostics_period_s": 0.5}
    g = suite_graph(tmp_path, NS, cfg, "fault_probe")
    rel = QoSProfile(depth=5000, reliability=ReliabilityPolicy.RELIABLE)
    obs = g.collect(Alert, f"{NS}/observations", rel)
    alerts = g.collect(Alert, f"{NS}/alerts", QoSProfile(
        depth=1000, reliability=ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.TRANSIENT_LOCAL))
    blocks = g.collect(AccelerationBlock, f"{NS}/blocks", rel,
                       lambda m: (stamp(m), [c.id for c in m.channels]))
    diag = g.collect(DiagnosticArray, "/diagnostics", rel)
    try:
        ingest = g.nodes[0]
        sent = 0
        died = 0.0
        for part in ("a", "b"):
            # the publisher is dead for at least 3 s, then comes back: the second process
            # starts (imports, discovers) during the outage and publishes 3 s after the first
            # one's last message was taken
            proc = g.start_publisher(["support.publish_fault_plan", f"{NS}/accel", part],
                                     child_env, f"{NS}/accel", f"fault_publisher_{part}",
                                     go_not_before=died + 3.0 if died else 0.0)
            assert g.spin_while_running(proc, 120, 0.0, 0.02) == 0
            sent += published(proc)
            # every message acknowledged is queued here: until ingest took them all
            assert g.spin_until(lambda n=sent: ingest.stage.blocks_in >= n, 60)
            died = time.monotonic()
        g.spin_for(0.5, 0.02)           # the observations and alerts of the last block
        counts = dict(ingest.stage.monitors[STATION].counts)
        counts["malformed"] = ingest.stage.rejected_malformed
    finally:
        g.close()

    stamps = fault_stamps()
    last_diag = {kv.key: kv.value for d in diag for s in d.status
                 if s.name == f"trackvib/{STATION}/ingest" for kv in s.values}
    rows = []
    key = {"malformed": "rejected_malformed"}
    for name, how, expected in FAULTS:
        t = stamps[name]
        seen = sorted({(o.source, o.condition) for o in obs
                       if o.kind == "sensor_fault" and o.severity > 0 and stamp(o) == t})
        raised = sorted({(a.source, a.condition) for a in alerts
                         if a.kind == "sensor_fault" and a.severity > 0 and stamp(a) == t})
        flowing = any(s > t and "rail_seat" in ids for s, ids in blocks)
        if expected is None:
            assert not seen, (name, seen)
        else:
            assert expected in seen and expected in raised, (name, seen, raised)
            assert counts[expected[1]] >= 1 and int(last_diag[key.get(expected[1],
                                                                     expected[1])]) >= 1
        assert flowing, name
        outcome = ", ".join(f"{c} on {s}" for s, c in raised) or "accepted, no alert"
        rows.append(f"| {name} | {how} | {outcome} | yes | "
                    + (f"{key.get(expected[1], expected[1])} = "
                       f"{last_diag[key.get(expected[1], expected[1])]}" if expected else "-")
                    + " |")
    TABLE.parent.mkdir(exist_ok=True)
    TABLE.write_text("| injected fault | how | alert raised (condition on source) | healthy "
                     "rail kept flowing | ingest counter on /diagnostics |\n"
                     "|---|---|---|---|---|\n" + "\n".join(rows) + "\n")


def test_the_docs_quote_the_fault_table():
    table = TABLE.read_text().strip().splitlines()
    page = (ROOT / "docs" / "robustness.md").read_text().splitlines()
    start = page.index(table[0])
    assert page[start:start + len(table)] == table
