"""IEC 61260-1:2014 fractional-octave bands, base-10 system.

Clause 5.2-5.5: octave ratio G = 10^(3/10); exact mid-band frequencies
f_m = f_r G^(x/b) for odd b and f_r G^((2x+1)/(2b)) for even b, f_r = 1000 Hz; band edges
f_1 = f_m G^(-1/(2b)), f_2 = f_m G^(+1/(2b)). Nominal labels (Annex E) are for display only.

Clause 5.10, Table 1: limits on the relative attenuation Delta A(Omega) = A(Omega) - A(1)
of a band filter at normalised frequencies Omega = f / f_m. The table is given for octave
bands (b = 1) at Omega = G^e; for fractional bands the breakpoints map by (eq. 8, 9)
  Omega_b = 1 + (G^(1/(2b)) - 1) / (G^(1/2) - 1) * (Omega_1 - 1)          for Omega_1 >= 1,
  Omega_b = 1 / (1 + (G^(1/(2b)) - 1) / (G^(1/2) - 1) * (1/Omega_1 - 1))  for Omega_1 < 1.
The mapping reproduces the third-octave breakpoints 1.02667, 1.05575, ..., 5.39195 of the
1995 edition. NOTE: the limit values below were transcribed without a copy of the standard
in this repository; compare them with your copy before certifying an instrument.
"""
from __future__ import annotations

import math

import numpy as np

G = 10.0 ** 0.3
REFERENCE_FREQUENCY_HZ = 1000.0

# Table 1 (octave exponents e of Omega = G^e, then class 1 and class 2 min/max relative
# attenuation in dB; inf = no upper limit). Symmetric in e.
_TABLE1 = (
    # e       c1 min  c1 max  c2 min  c2 max
    (0.0,     -0.4,   0.4,    -0.6,   0.6),
    (1 / 8,   -0.4,   1.1,    -0.6,   1.3),
    (1 / 4,   -0.4,   1.4,    -0.6,   1.6),
    (3 / 8,   -0.4,   2.0,    -0.6,   2.3),
    (1 / 2,   1.2,    5.3,    0.8,    5.5),
    (1.0,     18.0,   math.inf, 16.5, math.inf),
    (2.0,     42.5,   math.inf, 41.0, math.inf),
    (3.0,     62.0,   math.inf, 55.0, math.inf),
    (4.0,     75.0,   math.inf, 60.0, math.inf),
)

NOMINAL_THIRD_OCTAVE = (
    1.0, 1.25, 1.6, 2.0, 2.5, 3.15, 4.0, 5.0, 6.3, 8.0)  # x 10^k, Annex E


def band_index_range(f_low_hz: float, f_high_hz: float, bands_per_octave: int = 3) -> range:
    """Band numbers x whose mid-band frequency lies in [f_low_hz, f_high_hz]."""
    b = bands_per_octave
    lo = math.ceil(b * math.log(f_low_hz / REFERENCE_FREQUENCY_HZ, G) - 1e-9)
    hi = math.floor(b * math.log(f_high_hz / REFERENCE_FREQUENCY_HZ, G) + 1e-9)
    return range(lo, hi + 1)


def mid_frequency_hz(x, bands_per_octave: int = 3):
    """Exact mid-band frequency of band number x (0 = 1000 Hz), Hz (eq. 2, 3)."""
    b = bands_per_octave
    x = np.asarray(x, dtype=float)
    if b % 2:
        return REFERENCE_FREQUENCY_HZ * G ** (x / b)
    return REFERENCE_FREQUENCY_HZ * G ** ((2 * x + 1) / (2 * b))


def band_edges_hz(mid_hz, bands_per_octave: int = 3):
    """(lower, upper) band-edge frequencies of mid-band frequencies ``mid_hz``, Hz (eq. 4, 5)."""
    half = G ** (1.0 / (2 * bands_per_octave))
    mid = np.asarray(mid_hz, dtype=float)
    return mid / half, mid * half


def nominal_label(mid_hz: float) -> str:
    """Nominal display label of a one-third-octave (or octave) mid-band frequency: '31.5', '1000'."""
    k = math.floor(math.log10(mid_hz) + 1e-9)
    mant = mid_hz / 10 ** k
    best = min(NOMINAL_THIRD_OCTAVE + (10.0,), key=lambda n: abs(math.log(mant / n)))
    return f"{best * 10 ** k:g}"


def _map_breakpoint(omega_1: float, bands_per_octave: int) -> float:
    r = (G ** (1.0 / (2 * bands_per_octave)) - 1) / (G ** 0.5 - 1)
    if omega_1 >= 1:
        return 1 + r * (omega_1 - 1)
    return 1 / (1 + r * (1 / omega_1 - 1))


def acceptance_limits(bands_per_octave: int = 3, performance_class: int = 1):
    """Table 1 for ``bands_per_octave``: (Omega, min dB, max dB), breakpoints ascending."""
    if performance_class not in (1, 2):
        raise ValueError(f"performance_class must be 1 or 2, got {performance_class}")
    col = 1 if performance_class == 1 else 3
    rows = []
    for e, *lims in _TABLE1:
        lo, hi = lims[col - 1], lims[col]
        for sign in ((1,) if e == 0 else (-1, 1)):
            rows.append((_map_breakpoint(G ** (sign * e), bands_per_octave), lo, hi))
    rows.sort()
    omega, lo, hi = (np.array(v) for v in zip(*rows))  # type: ignore[assignment]
    return omega, lo, hi
