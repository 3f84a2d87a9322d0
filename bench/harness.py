"""Timing harness: warm-up, repeats, median and spread (min-max over repeats); and
interleaved pairs (A B A B ...) for a ratio that survives a busy machine: each pair's
ratio is taken from two runs a moment apart, so a load that comes and goes moves both,
and the row gives the median of the pairs' ratios with their spread (min-max)."""
from __future__ import annotations

import statistics
import time
from dataclasses import asdict, dataclass, fields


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
class Pairs:
    """Interleaved timings of ``a`` and its baseline ``b``: a[i] ran just before b[i]."""

    a_s: list
    b_s: list

    @property
    def a(self) -> Timing:
        return Timing(statistics.median(self.a_s), min(self.a_s), max(self.a_s), len(self.a_s))

    @property
    def b(self) -> Timing:
        return Timing(statistics.median(self.b_s), min(self.b_s), max(self.b_s), len(self.b_s))

    def time_ratios(self) -> tuple:
        """a / b per pair (for rows in seconds: value / baseline)."""
        return tuple(x / y for x, y in zip(self.a_s, self.b_s))

    def rate_ratios(self) -> tuple:
        """b / a per pair (for rows in units per second: the rate of a over that of b)."""
        return tuple(y / x for x, y in zip(self.a_s, self.b_s))


def interleaved_many(fns, *, pairs: int = 5, warmup: int = 1) -> list[list[float]]:
    """Run ``fns`` in turn, ``pairs`` rounds after ``warmup`` rounds; each function's
    figures, one a round. A function may return its own figure (a float: e.g. a process's
    CPU in cores); else its duration (s) is taken here."""
    if pairs < 5:
        raise ValueError("a median ratio needs at least 5 pairs")

    def once(fn) -> float:
        t0 = time.perf_counter()
        got = fn()
        el = time.perf_counter() - t0
        return float(got) if isinstance(got, (int, float)) and not isinstance(got, bool) \
            else el

    for _ in range(warmup):
        for fn in fns:
            once(fn)
    out: list[list[float]] = [[] for _ in fns]
    for _ in range(pairs):
        for k, fn in enumerate(fns):
            out[k].append(once(fn))
    return out


def interleaved(fn_a, fn_b, *, pairs: int = 5, warmup: int = 1) -> Pairs:
    """``fn_a`` and its baseline ``fn_b`` alternately (interleaved_many)."""
    a, b = interleaved_many((fn_a, fn_b), pairs=pairs, warmup=warmup)
    return Pairs(a, b)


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
    ratios: tuple = ()      # per interleaved pair (value / baseline each): the ratio's median

    @property
    def ratio(self) -> float:
        if self.ratios:
            return statistics.median(self.ratios)
        return self.value / self.baseline_value if self.baseline_value == self.baseline_value \
            and self.baseline_value else float("nan")

    @property
    def spread(self) -> str:
        """The pairs' ratios, min-max, and how many ("" without pairs)."""
        if not self.ratios:
            return ""
        return f"{min(self.ratios):.2f}-{max(self.ratios):.2f} over {len(self.ratios)} pairs"

    def as_dict(self) -> dict:
        d = asdict(self)
        d["ratio"] = self.ratio
        d["ratios"] = list(self.ratios)
        return d

    @classmethod
    def from_dict(cls, d: dict) -> Row:
        """The row ``as_dict`` wrote (its derived ``ratio`` is computed again)."""
        names = {f.name for f in fields(cls)}
        return cls(**{k: (tuple(v) if k == "ratios" else v) for k, v in d.items()
                      if k in names})
