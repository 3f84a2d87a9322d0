"""Simulated passes to a rosbag2 bag: acceleration blocks, a speed topic and the truth.

Layout: ``gap_s`` of sensor noise, pass 1, ``gap_s`` of noise, pass 2, ... (the noise has
the scenario's ASD); blocks of ``block_s`` (float32, m/s^2) on ``<ns>/accel``; one
std_msgs/Float64 (m/s) on ``<ns>/speed`` at each pass start; ``truth.json`` in the bag
folder (or ``<name>.truth.json`` beside a lone ``.mcap``) with each pass's truth record
and absolute axle times (ns).
"""
from __future__ import annotations

import json
import math
import shutil
from pathlib import Path

import numpy as np

from ..core.blocks import Block
from ..core.sim.simulate import SimResult
from .bags import BagError, BagWriter
from .messages import BLOCK_TYPE, block_to_rosbags
from .typestore import typestore

SPEED_TYPE = "std_msgs/msg/Float64"
T0_NS = 1_765_000_000_000_000_000   # a fixed epoch (2025-12-06), so that bags are reproducible


def write_simulation(path: str | Path, runs: list[SimResult], station: str = "sim_station",
                     gap_s: float = 3.0, block_s: float = 0.1, t0_ns: int = T0_NS,
                     noise_asd_m_s2_rthz: float = 0.002, seed: int = 0,
                     meta: dict | None = None) -> dict:
    """Write ``runs`` (same rate and channels) as one recording; returns the truth record."""
    path = Path(path)
    if not runs:
        raise BagError(f"{path}: nothing to write (no passes)")
    fs, channels = runs[0].sample_rate_hz, runs[0].channels
    if any(r.sample_rate_hz != fs or r.channels != channels for r in runs):
        raise BagError(f"{path}: every pass must have the same rate and channels")
    lone = path.suffix == ".mcap"
    folder = path.with_name(path.name + ".tmp") if lone else path
    if path.exists() or (lone and folder.exists()):
        raise BagError(f"{path}: exists already (a bag is never overwritten)")
    ns = f"/trackvib/{station}"
    rng = np.random.default_rng(seed)
    n_block = int(round(block_s * fs))
    gap = int(round(gap_s * fs))
    sigma = noise_asd_m_s2_rthz * math.sqrt(fs / 2)
    pieces, truth_passes, cursor = [], [], 0
    for k, r in enumerate(runs):
        pieces.append(rng.normal(0.0, sigma, (len(channels), gap)))
        cursor += gap
        start_ns = t0_ns + round(cursor * 1e9 / fs)
        truth_passes.append({"pass": k + 1, "start_ns": start_ns, **r.truth,
                             "axle_times_ns": [start_ns + round(t * 1e9)
                                               for t in r.truth["axle_times_s"]]})
        pieces.append(r.accel_m_s2)
        cursor += r.accel_m_s2.shape[1]
    pieces.append(rng.normal(0.0, sigma, (len(channels), gap + n_block)))
    data = np.hstack(pieces).astype(np.float32)
    ts = typestore()
    speed_cls = ts.types[SPEED_TYPE]
    n_blocks = data.shape[1] // n_block
    with BagWriter(folder) as w:
        w.add_topic(f"{ns}/accel", BLOCK_TYPE)
        w.add_topic(f"{ns}/speed", SPEED_TYPE)
        starts = iter(truth_passes)
        nxt = next(starts, None)
        for i in range(n_blocks):
            stamp = t0_ns + round(i * n_block * 1e9 / fs)
            while nxt is not None and nxt["start_ns"] <= stamp:
                w.write(f"{ns}/speed", nxt["start_ns"],
                        bytes(ts.serialize_cdr(speed_cls(data=float(nxt["speed_m_s"])),
                                               SPEED_TYPE)))
                nxt = next(starts, None)
            block = Block(station, i, stamp, fs, channels,
                          data[:, i * n_block:(i + 1) * n_block])
            w.write(f"{ns}/accel", stamp, bytes(ts.serialize_cdr(block_to_rosbags(block),
                                                                 BLOCK_TYPE)))
    truth = {"synthetic": True, "generator": "trackvib simulate", "station": station,
             "sample_rate_hz": fs, "block_s": block_s, "gap_s": gap_s,
             "channels": [c.id for c in channels], "passes": truth_passes, **(meta or {})}
    if lone:
        mcaps = sorted(folder.glob("*.mcap"))
        shutil.move(str(mcaps[0]), path)
        shutil.rmtree(folder)
        truth_path = path.with_name(path.stem + ".truth.json")
    else:
        truth_path = path / "truth.json"
    truth_path.write_text(json.dumps(truth, indent=1))
    return truth
