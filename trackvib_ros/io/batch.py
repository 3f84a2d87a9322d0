"""Batch analysis of many bags into a partitioned Parquet dataset (one task per bag).

A task streams its own bag through the offline core (core.station) and writes its rows as
``DATASET/passes/site=<station>/date=<YYYY-MM-DD>/<bag hash>.parquet`` (one row per pass
and rail channel: speed, corrugation risk, verdict, the strongest peak, the 1/3-octave
levels at the twin's pinned-pinned and P2 frequencies, the pass's fitted pad stiffness)
and then ``DATASET/_done/<bag hash>.json``; files appear atomically (temporary name, then
rename), so a task killed half-way leaves nothing and can simply run again. A bag whose
content hash is already done is skipped. Failures are returned, not raised.
"""
from __future__ import annotations

import hashlib
import json
import math
import os
import re
import time
from datetime import datetime, timezone
from pathlib import Path

from ..core.pipeline.config import StationConfig
from ..core.pipeline.results import CorrugationRecord, StationResult
from ..core.pipeline.station import StationAnalysis
from .bags import BagError
from .jsonio import to_jsonable
from .records import analyze_into
from .tracks import load_track
from .vehicles import load_vehicles

BAG_SUFFIXES = (".mcap", ".db3", ".bag")


def find_bags(inputs: list[str]) -> list[Path]:
    """Bag folders (with metadata.yaml) and lone bag files under the inputs, sorted."""
    out: list[Path] = []
    for item in map(Path, inputs):
        if item.is_file():
            out.append(item)
        elif (item / "metadata.yaml").is_file():
            out.append(item)
        elif item.is_dir():
            for root, dirs, files in os.walk(item):
                r = Path(root)
                if (r / "metadata.yaml").is_file():
                    out.append(r)
                    dirs.clear()
                    continue
                dirs[:] = sorted(d for d in dirs if not d.startswith("."))
                out += [r / f for f in sorted(files) if f.endswith(BAG_SUFFIXES)]
        else:
            raise BagError(f"{item}: no such bag or folder")
    return sorted(set(out))


def content_hash(bag: Path) -> str:
    """SHA-256 over the bag's data files (names and bytes), hex, 16 characters."""
    h = hashlib.sha256()
    files = [bag] if bag.is_file() else sorted(p for p in bag.iterdir()
                                               if p.suffix in BAG_SUFFIXES)
    for f in files:
        h.update(f.name.encode())
        with open(f, "rb") as fh:
            for chunk in iter(lambda: fh.read(1 << 20), b""):
                h.update(chunk)
    return h.hexdigest()[:16]


def _band_db(report: CorrugationRecord, freq_hz: float) -> float:
    mids, lv = report.third_octave_mid_hz, report.third_octave_db_re_1e_6_m_s2
    if not mids or not math.isfinite(freq_hz):
        return math.nan
    k = min(range(len(mids)), key=lambda i: abs(math.log(mids[i] / freq_hz)))
    ok = abs(math.log(mids[k] / freq_hz)) <= math.log(2) / 6 * 1.01
    return float(lv[k]) if ok else math.nan


def rows_from_station(result: StationResult, bag: str, bag_hash: str) -> list[dict]:
    """One row per pass and rail channel (plain values: the Parquet schema)."""
    res = result.resonances_hz
    fits = {f.pass_id: f for f in result.model_fits if not f.error}
    passes = {p.pass_id: p for p in result.passes}
    rows = []
    for r in result.corrugation_reports:
        p = passes[r.pass_id]
        fit = fits.get(r.pass_id)
        pad = next((q.value for q in fit.parameters if q.name == "support.pad_stiffness_n_m"),
                   math.nan) if fit else math.nan
        top = r.peaks[0] if r.peaks else None
        rows.append({
            "site": result.station, "bag": bag, "bag_hash": bag_hash,
            "pass_id": r.pass_id, "start_ns": p.start_ns, "end_ns": p.end_ns,
            "speed_m_s": p.speed_m_s, "channel": r.channel, "risk": r.risk,
            "verdict": r.verdict, "peak_frequency_hz": top.frequency_hz if top else None,
            "peak_wavelength_mm": top.wavelength_mm if top else None,
            "pinned_pinned_hz": res.get("pinned_pinned"),
            "level_pinned_pinned_db_re_1e-6_m_s2": _band_db(r, res.get("pinned_pinned", math.nan)),
            "p2_hz": res.get("p2"),
            "level_p2_db_re_1e-6_m_s2": _band_db(r, res.get("p2", math.nan)),
            "pad_stiffness_n_m": pad})
    return rows


def _write_atomic(path: Path, write) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    write(tmp)
    os.replace(tmp, path)


def path_component(name: str) -> str:
    """``name`` as one safe path component: characters other than letters, digits, ``_``,
    ``-`` and ``.`` become ``_``, leading dots go (no ``..``, no separators), at most 64
    characters; a station id from a bag never reaches outside the dataset."""
    out = re.sub(r"\.{2,}", "_", re.sub(r"[^A-Za-z0-9_.-]", "_", str(name))).lstrip(".")[:64]
    return out or "_"


def write_rows(dataset: Path, rows: list[dict], bag_hash: str) -> list[str]:
    import pyarrow as pa
    import pyarrow.parquet as pq

    groups: dict[tuple, list] = {}
    for r in rows:
        r["site"] = path_component(r["site"])     # the partition value is the path value
        day = datetime.fromtimestamp(r["start_ns"] * 1e-9, tz=timezone.utc).date().isoformat()
        groups.setdefault((r["site"], day), []).append(r)
    written = []
    for (site, day), grp in sorted(groups.items()):
        path = dataset / "passes" / f"site={path_component(site)}" / f"date={day}" / \
            f"{path_component(bag_hash)}.parquet"
        table = pa.Table.from_pylist([{k: v for k, v in r.items() if k != "site"}
                                      for r in grp])
        _write_atomic(path, lambda p, t=table: pq.write_table(t, p))
        written.append(str(path))
    return written


def analyze_bag_task(bag: str, dataset: str, config: StationConfig = StationConfig(),
                     with_model: bool = True, channel_map: dict | None = None) -> dict:
    """One task: skip if done, else analyse (the one StationPipeline), write the
    partitions, mark done. Never raises: a failure is returned with its reason."""
    t0 = time.monotonic()
    bag_p, ds = Path(bag), Path(dataset)
    out = {"bag": bag, "host": os.uname().nodename, "pid": os.getpid()}
    try:
        h = content_hash(bag_p)
        out["bag_hash"] = h
        done = ds / "_done" / f"{h}.json"
        if done.exists():
            return {**out, "status": "skipped", **json.loads(done.read_text())}
        stations: dict[str, StationAnalysis] = {}
        tr = load_track(config.twin.track, list(config.twin.overrides)) if with_model else None
        vehicles = load_vehicles(config.passes.vehicles)
        analyze_into(stations, bag_p, lambda s: StationAnalysis(s, tr, config, vehicles), None,
                     channel_map, None, config.ingest.imu_block_samples)
        results = [s.result() for s in stations.values()]
        rows = [r for res in results for r in rows_from_station(res, bag, h)]
        files = write_rows(ds, rows, h)
        summary = {"passes": sum(len(r.passes) for r in results), "rows": len(rows),
                   "stations": sorted(stations), "files": files}
        _write_atomic(done, lambda p: p.write_text(json.dumps(summary)))
        return {**out, "status": "analysed", "seconds": round(time.monotonic() - t0, 2),
                **summary, "results": [to_jsonable(r) for r in results]}
    except Exception as exc:  # noqa: BLE001 - one bad bag must not stop the others
        return {**out, "status": "failed", "error": f"{type(exc).__name__}: {exc}"}


def read_dataset(dataset: str | Path, site: str | None = None) -> list[dict]:
    """All rows (optionally of one site), sorted by site and pass start."""
    import pyarrow.dataset as pads

    root = Path(dataset) / "passes"
    if not root.is_dir():
        raise BagError(f"{dataset}: not a trackvib dataset (no passes/ folder)")
    ds = pads.dataset(root, format="parquet", partitioning="hive")
    table = ds.to_table(filter=(pads.field("site") == site) if site else None)
    rows = table.to_pylist()
    return sorted(rows, key=lambda r: (r["site"], r["start_ns"], r["channel"]))
