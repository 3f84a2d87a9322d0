"""``trackvib trend DATASET [--site S] [--plot PNG] [--json] [--alpha A] [--min-change C]``:
per-site trends over time from an ``analyze --dataset`` Parquet dataset: 1/3-octave levels
at the pinned-pinned and P2 frequencies, corrugation risk and fitted pad stiffness, one value
per pass (the mean over the site's rail channels). A trend is "detected" when its slope
differs from zero at significance ``alpha`` and the fitted change over the record exceeds
``min-change`` (relative; for levels in dB, ``min-change`` x 10 dB). Exit 1 when any
trend is detected."""
from __future__ import annotations

import json
import math
from collections import defaultdict

from ..core.pipeline.network import trend
from ..io.batch import read_dataset

QUANTITIES = {"pad_stiffness_n_m": ("pad stiffness", "N/m", False),
              "risk": ("corrugation risk", "1", False),
              "level_pinned_pinned_db_re_1e-6_m_s2": ("level at pinned-pinned",
                                                      "dB re 1e-6 m/s^2", True),
              "level_p2_db_re_1e-6_m_s2": ("level at P2", "dB re 1e-6 m/s^2", True)}


def add_parser(sub) -> None:
    p = sub.add_parser("trend", help="per-site trends from an analyze --dataset dataset")
    p.add_argument("dataset")
    p.add_argument("--site", help="one site (default: all)")
    p.add_argument("--alpha", type=float, default=0.01, help="significance of a trend")
    p.add_argument("--min-change", type=float, default=0.05,
                   help="smallest relative change over the record that counts")
    p.add_argument("--plot", help="PNG file with the time series")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=run)


def site_series(rows: list[dict]) -> dict:
    """{site: {quantity: [(stamp ns, value)]}}, one point per pass (mean over channels)."""
    acc: dict = defaultdict(lambda: defaultdict(lambda: defaultdict(list)))
    for r in rows:
        for q in QUANTITIES:
            v = r.get(q)
            if v is not None and math.isfinite(v):
                acc[r["site"]][q][(r["bag_hash"], r["pass_id"], r["start_ns"])].append(v)
    return {site: {q: sorted((k[2], sum(v) / len(v)) for k, v in pts.items())
                   for q, pts in qs.items()} for site, qs in acc.items()}


def run(args) -> int:
    rows = read_dataset(args.dataset, args.site)
    if not rows:
        raise ValueError(f"{args.dataset}: no rows" + (f" for site {args.site}" if args.site
                                                       else ""))
    series = site_series(rows)
    report, detected = {}, False
    for site in sorted(series):
        report[site] = {}
        for q, pts in series[site].items():
            name, unit, is_db = QUANTITIES[q]
            tr = trend(pts)
            big = (abs(tr.slope_per_day * (pts[-1][0] - pts[0][0]) * 1e-9 / 86400)
                   >= args.min_change * 10) if is_db else abs(tr.relative_change) >= \
                args.min_change
            hit = bool(math.isfinite(tr.p_value) and tr.p_value < args.alpha and big)
            detected |= hit
            report[site][q] = {"quantity": name, "unit": unit, "points": tr.points,
                               "first": pts[0][1], "last": pts[-1][1],
                               "slope_per_day": tr.slope_per_day, "p_value": tr.p_value,
                               "relative_change": tr.relative_change, "detected": hit}
    if args.json:
        print(json.dumps(report, indent=1))
    else:
        for site, qs in report.items():
            print(f"site {site}:")
            for q in QUANTITIES:
                if q not in qs:
                    continue
                t = qs[q]
                flag = "TREND" if t["detected"] else "     "
                print(f"  {flag} {t['quantity']:24s} {t['first']:12.4g} -> {t['last']:12.4g} "
                      f"{t['unit']:18s} slope {t['slope_per_day']:+.3g}/day "
                      f"(p = {t['p_value']:.2g}, {t['points']} passes)")
    if args.plot:
        _plot(series, args.plot)
    return 1 if detected else 0


def _plot(series: dict, path: str) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    qs = list(QUANTITIES)
    fig, axes = plt.subplots(len(qs), 1, figsize=(8, 2.4 * len(qs)), sharex=True)
    t0 = min(p[0] for s in series.values() for pts in s.values() for p in pts)
    for ax, q in zip(axes, qs):
        for site, s in sorted(series.items()):
            pts = s.get(q, [])
            ax.plot([(t - t0) * 1e-9 / 86400 for t, _ in pts], [v for _, v in pts], "o-",
                    label=site)
        ax.set_ylabel(f"{QUANTITIES[q][0]}\n({QUANTITIES[q][1]})", fontsize=8)
    axes[-1].set_xlabel("days")
    axes[0].legend(fontsize=7)
    fig.savefig(path, dpi=90, bbox_inches="tight")
    plt.close(fig)
