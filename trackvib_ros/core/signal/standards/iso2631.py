"""ISO 2631-1:1997 frequency weighting Wk (whole-body vibration, vertical), Annex A.

Wk(s) = H_h H_l H_t H_s with, for omega_i = 2 pi f_i:
  band limiting   H_h = s^2 / (s^2 + omega_1 s / Q_1 + omega_1^2),    f_1 = 0.4 Hz, Q_1 = 1/sqrt2
                  H_l = omega_2^2 / (s^2 + omega_2 s / Q_2 + omega_2^2), f_2 = 100 Hz, Q_2 = 1/sqrt2
  a-v transition  H_t = (1 + s/omega_3) / (1 + s/(Q_4 omega_4) + s^2/omega_4^2),
                  f_3 = f_4 = 12.5 Hz, Q_4 = 0.63
  upward step     H_s = (s^2 + omega_5 s/Q_5 + omega_5^2) / (s^2 + omega_6 s/Q_6 + omega_6^2),
                  f_5 = 2.37 Hz, Q_5 = 0.91, f_6 = 3.35 Hz, Q_6 = 0.91.
Checked in the tests against the weighting factors of ISO 2631-1 Table 3 (e.g. 0.482 at
1 Hz, 1.036 at 8 Hz, 0.186 at 63 Hz).
"""
from __future__ import annotations

import math

import numpy as np

_F = dict(f1=0.4, f2=100.0, f3=12.5, f4=12.5, f5=2.37, f6=3.35)
_Q = dict(q1=1 / math.sqrt(2), q2=1 / math.sqrt(2), q4=0.63, q5=0.91, q6=0.91)


def wk_response(frequencies_hz) -> np.ndarray:
    """Complex Wk weighting at ``frequencies_hz`` (dimensionless; |Wk| about 1 at 4-8 Hz)."""
    s = 2j * np.pi * np.asarray(frequencies_hz, dtype=float)
    w1, w2, w3, w4, w5, w6 = (2 * np.pi * _F[k] for k in ("f1", "f2", "f3", "f4", "f5", "f6"))
    q1, q2, q4, q5, q6 = (_Q[k] for k in ("q1", "q2", "q4", "q5", "q6"))
    hh = s ** 2 / (s ** 2 + w1 * s / q1 + w1 ** 2)
    hl = w2 ** 2 / (s ** 2 + w2 * s / q2 + w2 ** 2)
    ht = (1 + s / w3) / (1 + s / (q4 * w4) + s ** 2 / w4 ** 2)
    hs = (s ** 2 + w5 * s / q5 + w5 ** 2) / (s ** 2 + w6 * s / q6 + w6 ** 2)
    return hh * hl * ht * hs


def wk_weighted_psd(psd, frequencies_hz) -> np.ndarray:
    """PSD weighted by |Wk|^2, same unit as ``psd`` ((m/s^2)^2/Hz)."""
    return np.asarray(psd, dtype=float) * np.abs(wk_response(frequencies_hz)) ** 2
