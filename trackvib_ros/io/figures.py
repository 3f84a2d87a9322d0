"""Figures written as files (matplotlib, Agg): the per-site trend plot."""
from __future__ import annotations

from datetime import datetime, timezone


def trend_plot(series: dict, quantities: dict, path: str) -> None:
    """One panel per quantity, one line per site, against UTC dates; ``series`` as
    core.pipeline.trends.site_series gives it, ``quantities`` its QUANTITIES table."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    qs = list(quantities)
    fig, axes = plt.subplots(len(qs), 1, figsize=(8, 2.4 * len(qs)), sharex=True)
    for ax, q in zip(axes, qs):
        for site, s in sorted(series.items()):
            pts = s.get(q, [])
            ax.plot([datetime.fromtimestamp(t * 1e-9, tz=timezone.utc) for t, _ in pts],
                    [v for _, v in pts], "o-", label=site)
        ax.set_ylabel(f"{quantities[q][0]}\n({quantities[q][1]})", fontsize=8)
        ax.ticklabel_format(axis="y", useOffset=False, style="plain")
    axes[-1].set_xlabel("date (UTC)")
    axes[0].legend(fontsize=7)
    fig.autofmt_xdate()
    fig.savefig(path, dpi=90, bbox_inches="tight")
    plt.close(fig)
