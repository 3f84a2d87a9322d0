"""``trackvib analyze BAG... --out DIR [--topics ...] [--channel-map FILE] [--track T]``:
the live suite's core run offline over recorded bags (trackvib blocks or sensor_msgs/Imu
topics of bags recorded by others), streaming, one station at a time per bag. Writes
``results.json`` and a self-contained ``report.html``; shows a progress bar on a terminal.
A bag that cannot be read is reported (file and error) and the others are still analysed;
the exit code is then 2."""
from __future__ import annotations

import json
import os
import sys
import time
from pathlib import Path

from .. import __version__
from ..core.pipeline.station import StationAnalysis, StationConfig
from ..io.bags import BagError, bag_info
from ..io.records import analyze_into
from ..io.report_html import write_report
from ..io.tracks import load_track, load_yaml


def add_parser(sub) -> None:
    p = sub.add_parser("analyze", help="offline analysis of bags: results.json + report.html")
    p.add_argument("bags", nargs="+", help="bag folders, lone .mcap/.db3 or ROS 1 .bag files")
    p.add_argument("--out", required=True, help="output folder (new or empty)")
    p.add_argument("--topics", nargs="*", help="only these topics")
    p.add_argument("--channel-map", help="YAML {imu topic: {id, location, axis, station}}")
    p.add_argument("--track", default="metro-tangent-dtvi",
                   help="track preset or YAML for the twin ('none': no model)")
    p.add_argument("--speed-kmh", type=float, default=0.0,
                   help="train speed for every pass (default: the bag's <ns>/speed topic, "
                        "else the axle spacing)")
    p.add_argument("--frame", type=float, default=1.0, help="spectrogram frame, s")
    p.add_argument("--no-progress", action="store_true")
    batch = p.add_argument_group("batch mode (many bags, on Dask)")
    batch.add_argument("--dataset", help="write a partitioned Parquet dataset (site, date) "
                                         "here; bags already in it are skipped (content hash)")
    batch.add_argument("--workers", type=int, default=os.cpu_count() or 1,
                       help="local Dask cluster size (0: serial, in this process)")
    batch.add_argument("--scheduler", help="address of an existing Dask scheduler, e.g. "
                                           "tcp://10.0.0.5:8786")
    p.set_defaults(func=run)


class _Progress:
    def __init__(self, name: str, total: int, enabled: bool):
        self.name, self.total, self.enabled = name, max(1, total), enabled
        self.last = -1

    def __call__(self, k: int) -> None:
        pct = min(100, 100 * k // self.total)
        if self.enabled and pct != self.last:
            self.last = pct
            bar = "#" * (pct // 4)
            print(f"\r{self.name[-40:]:40s} [{bar:25s}] {pct:3d}%", end="", file=sys.stderr,
                  flush=True)

    def done(self) -> None:
        if self.enabled:
            print(file=sys.stderr)


def run(args) -> int:
    out = Path(args.out)
    if out.exists() and any(out.iterdir()):
        raise OSError(f"{out} exists and is not empty: choose another --out")
    cmap = load_yaml(args.channel_map) if args.channel_map else None
    if args.dataset:
        return _run_batch(args, out, cmap)
    track = None if args.track == "none" else load_track(args.track)
    cfg = StationConfig(frame_s=args.frame, speed_m_s=args.speed_kmh / 3.6)
    tty = sys.stderr.isatty() and not args.no_progress
    results = analyze_bags(args.bags, out, track, cfg, args.topics, cmap, tty)
    n_pass = sum(len(s["passes"]) for s in results["stations"])
    print(f"analysed {len(results['bags'])} bag(s), {len(results['stations'])} station(s), "
          f"{n_pass} passes in {results['wall_time_s']} s: {out / 'results.json'}, "
          f"{out / 'report.html'}")
    for e in results["errors"]:
        print(f"  could not read {e['file']}: {e['error']}", file=sys.stderr)
    return 2 if results["errors"] else 0


def analyze_bags(bag_paths, out: Path, track, cfg: StationConfig, topics=None, cmap=None,
                 progress: bool = False) -> dict:
    """Analyse the bags one after the other (stations carried across them) and write
    ``out/results.json`` and ``out/report.html``; unreadable bags are listed, not raised."""
    stations: dict[str, StationAnalysis] = {}
    bags, errors = [], []
    t0 = time.monotonic()
    for bag in bag_paths:
        try:
            info = bag_info(bag)
            prog = _Progress(str(bag), info["messages"], progress)
            n_blocks = analyze_into(stations, bag, lambda s: StationAnalysis(s, track, cfg),
                                    topics, cmap, progress=prog)
            prog.done()
            bags.append({"file": str(bag), "messages": info["messages"], "blocks": n_blocks,
                         "duration_s": round(info["duration_s"], 3)})
            if n_blocks == 0:
                errors.append({"file": str(bag), "error": "no AccelerationBlock or "
                               "sensor_msgs/Imu messages could be read"})
        except BagError as exc:
            errors.append({"file": str(bag), "error": str(exc)})
            print(f"\ntrackvib analyze: {exc} (going on with the other bags)", file=sys.stderr)
    out.mkdir(parents=True, exist_ok=True)
    results = {"version": __version__, "bags": bags, "errors": errors,
               "track": None if track is None else track.name,
               "units": {"psd": "(m/s^2)^2/Hz", "levels": "dB re 1e-6 m/s^2",
                         "stamps": "ns since the epoch of the recording clock"},
               "stations": [s.result() for s in stations.values()],
               "wall_time_s": round(time.monotonic() - t0, 2)}
    (out / "results.json").write_text(json.dumps(results, indent=1))
    write_report(out / "report.html", results)
    return results


def _run_batch(args, out: Path, cmap) -> int:
    from ..io.batch import find_bags
    from .batch import print_progress, run_batch

    if args.topics:
        raise ValueError("--topics is not supported with --dataset (every topic is read)")
    bags = find_bags(args.bags)
    if not bags:
        raise ValueError("no bags found in the inputs")
    if args.track != "none":
        load_track(args.track)              # refuse a bad track before starting workers
    t0 = time.monotonic()
    results = run_batch(bags, Path(args.dataset), workers=args.workers,
                        scheduler=args.scheduler, track=args.track,
                        speed_m_s=args.speed_kmh / 3.6, channel_map=cmap,
                        on_result=None if args.no_progress else print_progress(len(bags)))
    out.mkdir(parents=True, exist_ok=True)
    stations = [{**st, "station": f"{st['station']} ({Path(r['bag']).name})"}
                for r in results for st in r.get("results", [])]
    errors = [{"file": r["bag"], "error": r["error"]} for r in results
              if r["status"] == "failed"]
    summary = {"version": __version__, "dataset": args.dataset,
               "bags": [{k: v for k, v in r.items() if k != "results"} for r in results],
               "errors": errors, "stations": stations,
               "wall_time_s": round(time.monotonic() - t0, 2)}
    (out / "results.json").write_text(json.dumps(summary, indent=1))
    write_report(out / "report.html", summary)
    counts = {k: sum(1 for r in results if r["status"] == k)
              for k in ("analysed", "skipped", "failed")}
    print(f"{len(bags)} bags: {counts['analysed']} analysed, {counts['skipped']} skipped "
          f"(already in {args.dataset}), {counts['failed']} failed, in "
          f"{summary['wall_time_s']} s; {out / 'results.json'}")
    return 2 if errors else 0

