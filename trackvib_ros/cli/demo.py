"""``trackvib demo [BAG] [--out DIR]``: the main job on the embedded default.

Replays a bag of acceleration blocks (default: the bundled bags/metro_tangent_sim, made by
the vehicle-track simulator; its speed topic is replayed too)
through the whole live suite in this process, prints the alerts as they come, records the
suite's outputs to an MCAP bag and writes a JSON report of passes, corrugation reports,
model state and alerts, then the offline report of the same bag (``offline/results.json``
and ``offline/report.html``, as ``trackvib analyze`` makes them). Blocks are published one at a time and the executor is run until
the suite has taken each one, so the results do not depend on machine speed.
"""
from __future__ import annotations

import json
import math
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
DEFAULT_BAG = ROOT / "bags" / "metro_tangent_sim"
NS = "/trackvib/demo_station"
OUTPUTS = {"alerts": "trackvib_msgs/msg/Alert", "passby": "trackvib_msgs/msg/PassBy",
           "corrugation": "trackvib_msgs/msg/CorrugationReport",
           "band_levels": "trackvib_msgs/msg/BandLevels",
           "model_state": "trackvib_msgs/msg/TrackModelState"}
SEVERITY = {0: "OK", 1: "INFO", 2: "WARNING", 3: "ALARM"}
SPEED_TYPE = "std_msgs/msg/Float64"


def add_parser(sub) -> None:
    p = sub.add_parser("demo", help="replay a bag (default: the bundled demo bag) through the "
                                    "suite, print alerts, record outputs and a report")
    p.add_argument("bag", nargs="?", default=str(DEFAULT_BAG))
    p.add_argument("--out", default="trackvib-demo-out", help="output folder (new or empty)")
    p.add_argument("--params", help="extra ROS parameter file")
    p.set_defaults(func=run)


def _num(v):
    return None if isinstance(v, float) and not math.isfinite(v) else v


def run(args) -> int:
    import rclpy

    from ..io.bags import BagWriter, bag_info
    from ..io.messages import BLOCK_TYPE
    from ..ros.replay import BagReplayer, ReplayOptions
    from ..ros.suite import make_executor, make_suite

    out = Path(args.out)
    if out.exists() and any(out.iterdir()):
        raise OSError(f"{out} exists and is not empty: choose another --out")
    out.mkdir(parents=True, exist_ok=True)
    topics = bag_info(args.bag)["topics"]
    block_topics = [t["topic"] for t in topics if t["type"] == BLOCK_TYPE]
    speed_topics = [t["topic"] for t in topics if t["type"] == SPEED_TYPE
                    and t["topic"].endswith("/speed")][:1]
    if not block_topics:
        raise ValueError(f"{args.bag}: no {BLOCK_TYPE} messages")
    params = out / "demo_params.yaml"
    params.write_text(json.dumps({"/**": {"ros__parameters": {
        "reliable": True, "queue_depth": 4000, "station_id": "demo_station",
        "track": "metro-tangent-dtvi", "baseline_passes": 3,
        # a measured train speed in the bag (the simulator's) is used; else the axle spacing
        "speed_source": "topic" if speed_topics else "axles"}}}))
    ros_args = ["--ros-args", "--params-file", str(params)] + \
        (["--params-file", args.params] if args.params else [])
    context = rclpy.context.Context()
    rclpy.init(args=["trackvib-demo", *ros_args], context=context)
    alerts = []

    def show(alert, station):
        alerts.append(alert)
        print(f"ALERT [{station}] {SEVERITY.get(alert.severity, alert.severity):7s} "
              f"{alert.kind:16s} {alert.source}: {alert.reason}", flush=True)

    nodes = make_suite(NS, context=context, on_alert=show)
    tap = rclpy.create_node("demo_recorder", context=context)
    replayer = BagReplayer(tap, args.bag, ReplayOptions(
        topics=block_topics + speed_topics,
        remap={**{t: f"{NS}/accel" for t in block_topics},
               **{t: f"{NS}/speed" for t in speed_topics}}))
    bag = BagWriter(out / "suite_output")
    collected = {name: [] for name in OUTPUTS}
    typed = {}
    for name, msgtype in OUTPUTS.items():
        topic = f"{NS}/{name}"
        bag.add_topic(topic, msgtype)
        cls = _ros_class(msgtype)
        typed[name] = cls
        tap.create_subscription(cls, topic, lambda raw, t=topic, n=name: _record(
            bag, tap, t, n, raw, collected), _qos_for(name), raw=True)
    executor = make_executor("single", context)
    for n in [*nodes, tap]:
        executor.add_node(n)
    t0 = time.monotonic()
    ingest = nodes[0]

    def spin(timeout_s):
        executor.spin_once(timeout_sec=timeout_s)

    def taken(_):          # the suite has taken every block published (forwarded or rejected)
        k = sum(replayer.published_by_topic.get(t, 0) for t in block_topics)
        done = ingest.blocks_out + sum(m.blocks_rejected for m in ingest.monitors.values()) >= k
        if done:
            for _ in range(20):
                executor.spin_once(timeout_sec=0.0)
        return done

    try:
        pub = replayer.publishers[block_topics[0]]
        while pub.get_subscription_count() < 3 and time.monotonic() - t0 < 10:
            executor.spin_once(timeout_sec=0.05)
        replayer.play(spin, lockstep=taken)
        end = time.monotonic() + 2.0
        while time.monotonic() < end:
            executor.spin_once(timeout_sec=0.05)
    except KeyboardInterrupt:
        print("interrupted: writing what was recorded", file=sys.stderr)
    finally:
        bag.close()
        executor.shutdown()
        for n in [*nodes, tap]:
            n.destroy_node()
        context.try_shutdown()
    report = _report(args.bag, collected, typed, alerts, time.monotonic() - t0,
                     replayer.published)
    (out / "report.json").write_text(json.dumps(report, indent=2))
    print(f"\n{replayer.published} blocks replayed in {report['wall_time_s']} s; "
          f"{len(report['passes'])} passes, {len(alerts)} alerts")
    for r in report["corrugation_reports"]:
        print(f"  pass {r['pass_id']} {r['channel']}: risk {r['risk']:.2f}  {r['verdict']}")
    print(f"recorded {bag.count} messages to {out / 'suite_output'}; report {out / 'report.json'}")
    # the offline report of the same bag (the analyze verb's core and HTML report)
    from ..core.pipeline.station import StationConfig
    from ..io.tracks import load_track
    from .analyze import analyze_bags
    offline = analyze_bags([args.bag], out / "offline", load_track("metro-tangent-dtvi"),
                           StationConfig())
    print(f"offline analysis: {sum(len(s['passes']) for s in offline['stations'])} passes; "
          f"{out / 'offline' / 'report.html'}")
    return 0


def _ros_class(msgtype: str):
    import importlib
    pkg, _, name = msgtype.split("/")
    return getattr(importlib.import_module(f"{pkg}.msg"), name)


def _qos_for(name: str):
    from ..ros.qos import events_qos, latched_qos
    return latched_qos(100) if name in ("alerts", "model_state") else events_qos(4000)


def _record(bag, node, topic, name, raw, collected):
    bag.write(topic, node.get_clock().now().nanoseconds, raw)
    collected[name].append(raw)


def _report(bag_path, collected, typed, alerts, wall, n_blocks) -> dict:
    from rclpy.serialization import deserialize_message
    msgs = {k: [deserialize_message(r, typed[k]) for r in v] for k, v in collected.items()}
    state = msgs["model_state"][-1] if msgs["model_state"] else None
    return {
        "bag": str(bag_path), "blocks": n_blocks, "wall_time_s": round(wall, 2),
        "passes": [{"pass_id": p.pass_id, "speed_m_s": round(p.speed_m_s, 3),
                    "speed_km_h": round(p.speed_m_s * 3.6, 2), "axles": len(p.axle_times),
                    "start_s": p.start.sec + p.start.nanosec * 1e-9,
                    "end_s": p.end.sec + p.end.nanosec * 1e-9} for p in msgs["passby"]],
        "corrugation_reports": [{
            "pass_id": r.pass_id, "channel": r.channel_id, "risk": round(float(r.risk), 3),
            "risk_terms": dict(zip(r.risk_terms, [round(float(v), 3) for v in r.risk_term_values])),
            "verdict": r.verdict,
            "peaks": [{"frequency_hz": round(p.frequency_hz, 2),
                       "wavelength_mm": _num(round(p.wavelength_m * 1e3, 2)),
                       "level_db_re_1e-6_m_s2": round(float(p.level_db), 2),
                       "snr_db": round(float(p.snr_db), 1),
                       "nearest_resonance": p.nearest_resonance} for p in r.peaks[:3]],
        } for r in msgs["corrugation"]],
        "model": None if state is None else {
            "source": state.model_source, "passes_fitted": state.passes_fitted,
            "fit_quality_r2": _num(float(state.fit_quality)),
            "parameters": [{"name": n, "value": _num(float(v)), "std": _num(float(s)), "unit": u}
                           for n, v, s, u in zip(state.parameter_names, state.parameter_values,
                                                 state.parameter_std, state.parameter_units)],
            "resonances_hz": {r.name: round(r.frequency_hz, 2) for r in state.resonances}},
        "alerts": [{"kind": a.kind, "severity": SEVERITY.get(a.severity, a.severity),
                    "source": a.source, "pass_id": a.pass_id, "reason": a.reason,
                    "frequency_hz": _num(a.frequency_hz), "wavelength_m": _num(a.wavelength_m),
                    "speed_m_s": _num(a.speed_m_s)} for a in alerts],
        "band_level_messages": len(msgs["band_levels"]),
    }
