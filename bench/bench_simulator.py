"""Simulator speed as a ratio to real time (issue target: a 4-axle pass at 60 km/h with
output at 25.6 kHz faster than real time on one core) and offline-analysis throughput
against the same core run on the same samples already in memory, with a bare rosbags read
of the file quoted alongside."""
from __future__ import annotations

import time
from pathlib import Path

from .harness import Row

ROOT = Path(__file__).resolve().parents[1]


def _sim_rows(quick: bool) -> list[Row]:
    from trackvib_ros.core.sim.finite_track import build_finite_track
    from trackvib_ros.core.sim.scenarios import scenario_config
    from trackvib_ros.core.sim.simulate import layout, simulate
    from trackvib_ros.core.track.blas import single_blas_thread

    cfg = scenario_config("metro-tangent-roaring", sample_rate_hz=25600.0)
    with single_blas_thread():
        t0 = time.perf_counter()
        model = build_finite_track(cfg.track, layout(cfg)["n_cells"], cfg.elements_per_bay,
                                   cfg.f_max_hz)
        build = time.perf_counter() - t0
        best = None
        for _ in range(1 if quick else 3):
            t0 = time.perf_counter()
            res = simulate(cfg, model)
            el = time.perf_counter() - t0
            best = el if best is None else min(best, el)
    sim_s = res.truth["duration_s"]
    case = (f"metro-tangent-roaring: 4-axle car at 60 km/h, {res.truth['modes']} modes, "
            f"25.6 kHz, {sim_s:.2f} s of signal, one core")
    return [Row("simulator", case + ": integration", sim_s / best, "x real time",
                note=f"wall time {best:.2f} s"),
            Row("simulator", case + ": with the model build", sim_s / (best + build),
                "x real time", note=f"model build {build:.2f} s")]


def _analyze_rows(quick: bool) -> list[Row]:
    from rosbags.highlevel import AnyReader

    from trackvib_ros.core.pipeline.station import StationAnalysis
    from trackvib_ros.core.track.presets import preset
    from trackvib_ros.io.bags import read_blocks
    from trackvib_ros.io.records import analyze_into
    from trackvib_ros.io.typestore import typestore

    bag = ROOT / "bags" / "metro_tangent_sim"
    blocks = [b for _, b in read_blocks(bag)]
    samples = sum(b.samples.size for b in blocks)
    track = preset("metro-tangent-dtvi")

    def in_memory():
        st = StationAnalysis("sim_station", track)
        st.set_speed(60 / 3.6)           # as the bag's speed topic does
        for b in blocks:
            st.feed(b)
        return st.result()

    def from_bag():
        stations = {}
        analyze_into(stations, bag, lambda s: StationAnalysis(s, track))
        return [st.result() for st in stations.values()]

    def bare_read():
        with AnyReader([bag], default_typestore=typestore()) as r:
            return sum(len(raw) for _, _, raw in r.messages())

    reps = 1 if quick else 3
    t = {f.__name__: min(_time(f) for _ in range(reps)) for f in (in_memory, from_bag, bare_read)}
    msamp = samples / 1e6
    return [Row("analyze", f"{bag.name}: {len(blocks)} blocks, {msamp:.1f} Msamples, from the bag",
                msamp / t["from_bag"], "Msamples/s", "same core, blocks in memory",
                msamp / t["in_memory"]),
            Row("analyze", f"{bag.name}: bare rosbags read of the file", msamp / t["bare_read"],
                "Msamples/s", "", float("nan"))]


def _time(fn) -> float:
    t0 = time.perf_counter()
    fn()
    return time.perf_counter() - t0


def run(quick: bool) -> list[Row]:
    return _sim_rows(quick) + _analyze_rows(quick)
