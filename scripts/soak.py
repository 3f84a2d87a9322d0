"""Soak test (not in CI): the live suite in its own process at the benchmark load for a long
time; reports dropped blocks, CPU and the suite's memory over time.

Usage: .venv/bin/python scripts/soak.py [--channels 32] [--fs 25600] [--seconds 3600]
Writes the result as JSON to stdout and to bench/results/soak.json.
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def main() -> int:
    from bench.bench_suite import run_config

    ap = argparse.ArgumentParser()
    ap.add_argument("--channels", type=int, default=32)
    ap.add_argument("--fs", type=float, default=25600.0)
    ap.add_argument("--seconds", type=float, default=3600.0)
    args = ap.parse_args()
    t0 = time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime())
    r = run_config(args.channels, args.fs, args.seconds, rss_every_s=30.0)
    rss = [kb for _, kb in r["rss_kb"]]
    # growth after the first 5 minutes (buffers and baselines fill up first)
    late = [(t, kb) for t, kb in r["rss_kb"] if t >= 300] or r["rss_kb"]
    growth = (late[-1][1] - late[0][1]) / max(1e-9, (late[-1][0] - late[0][0]) / 3600)
    out = {"started": t0, **{k: r[k] for k in ("channels", "fs", "seconds", "published",
                                               "received", "lost", "cores", "reports",
                                               "latency_median_s", "latency_p99_s")},
           "rss_first_kb": rss[0] if rss else None, "rss_last_kb": rss[-1] if rss else None,
           "rss_max_kb": max(rss) if rss else None,
           "rss_growth_after_5_min_kb_per_h": round(growth, 1), "rss_samples": r["rss_kb"]}
    (ROOT / "bench" / "results").mkdir(parents=True, exist_ok=True)
    (ROOT / "bench" / "results" / "soak.json").write_text(json.dumps(out, indent=1))
    print(json.dumps({k: v for k, v in out.items() if k != "rss_samples"}, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
