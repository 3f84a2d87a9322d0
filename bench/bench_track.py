"""Track model timings (absolute ms on this CPU; issue targets: bounds + resonance table
under 50 ms, receptance at 2000 frequencies under 1 s, so the twin can be refitted each pass).
"""
from __future__ import annotations

import numpy as np

from .harness import Row, measure


def run(quick: bool) -> list[Row]:
    from trackvib_ros.core.track.periodic import analyse
    from trackvib_ros.core.track.presets import preset
    from trackvib_ros.core.track.receptance import rail_receptance
    from trackvib_ros.core.track.resonances import resonance_table

    rows = []
    for name in ("crts2-slab", "metro-tangent-dtvi", "crts2-slab-damper-500", "beijing-ladder"):
        track = preset(name)

        def bounds_and_table():
            resonance_table(track, periodic=analyse(track))

        t = measure(bounds_and_table, repeats=3 if quick else 10)
        rows.append(Row("track", f"bounds + resonance table, {name}", t.median_s * 1e3, "ms"))
    n_f = 2000
    freqs = np.linspace(10, 1500, n_f)
    for name in ("crts2-slab", "beijing-ladder"):
        track = preset(name)
        t = measure(lambda: rail_receptance(track, freqs), repeats=1 if quick else 3, warmup=0)
        rows.append(Row("track", f"receptance at {n_f} frequencies, {name}", t.median_s * 1e3, "ms"))
    return rows
