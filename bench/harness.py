"""Timing harness: warm-up, repeats, median and spread (min-max over repeats)."""
from __future__ import annotations

import statistics
import time
from dataclasses import asdict, dataclass


@dataclass
class Timing:
    median_s: float
    min_s: float
    max_s: float
    repeats: int

    def rate(self, units: float) -> float:
        """units per second at the median time."""
        return units / self.median_s

    def as_dict(self) -> dict:
        return asdict(self)


def measure(fn, *, repeats: int = 5, warmup: int = 1) -> Timing:
    for _ in range(warmup):
        fn()
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return Timing(statistics.median(times), min(times), max(times), repeats)


@dataclass
class Row:
    """One benchmark row: what, the figure, its unit, the baseline figure and their ratio."""

    bench: str
    case: str
    value: float
    unit: str
    baseline: str = ""
    baseline_value: float = float("nan")
    note: str = ""

    @property
    def ratio(self) -> float:
        return self.value / self.baseline_value if self.baseline_value == self.baseline_value \
            and self.baseline_value else float("nan")

    def as_dict(self) -> dict:
        d = asdict(self)
        d["ratio"] = self.ratio
        return d
