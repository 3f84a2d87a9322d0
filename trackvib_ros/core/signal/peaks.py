"""Spectral peaks of a PSD: height over a noise floor, sub-bin frequency, width, level.

Noise floor: running median of the PSD over ``floor_width_hz``, divided by the median of a
chi-square variable with 2K degrees of freedom over its mean (K = effective averages), since
a Welch estimate of a flat spectrum is distributed as S chi2(2K) / 2K and its median lies
below S (ln 2 for K = 1). Sub-bin frequency: parabola through the log PSD at the peak bin
and its neighbours (Gaussian interpolation; M. Gasior, J. L. Gonzalez, CERN AB-Note-2004-021).
Width: full width at half power (-3 dB), scipy.signal.peak_widths. Level: mean square of
the bins within +-``lobe_bins`` of the peak (the window's main lobe), dB re 1e-6 m/s^2.
"""
from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np
import scipy.ndimage
import scipy.signal
import scipy.stats

from ..errors import InputError
from .levels import level_db


@dataclass(frozen=True)
class Peak:
    """frequency_hz, width_hz (Hz); level_db (dB re 1e-6 m/s^2); snr_db (dB over the floor)."""

    frequency_hz: float
    width_hz: float
    level_db: float
    snr_db: float


def noise_floor(psd, resolution_hz: float, floor_width_hz: float, averages: float = 1.0):
    """Running-median floor of ``psd``, corrected to the mean of a chi2(2K)/2K estimate."""
    psd = np.asarray(psd, dtype=float)
    width = max(3, int(round(floor_width_hz / resolution_hz)) | 1)
    med = scipy.ndimage.median_filter(psd, size=width, mode="nearest")
    dof = 2.0 * max(averages, 1.0)
    return med / (scipy.stats.chi2.ppf(0.5, dof) / dof)


def find_peaks(psd, resolution_hz: float, *, averages: float = 1.0, min_snr_db: float = 6.0,
               max_peaks: int = 10, f_min_hz: float = 0.0, f_max_hz: float | None = None,
               floor_width_hz: float | None = None, lobe_bins: int = 2) -> list[Peak]:
    """Peaks of a one-sided PSD ((m/s^2)^2/Hz, bin 0 at 0 Hz), strongest (snr) first."""
    psd = np.asarray(psd, dtype=float)
    if psd.ndim != 1 or psd.size < 8:
        raise InputError(f"need a 1-D PSD of at least 8 bins, got shape {psd.shape}")
    if not np.all(np.isfinite(psd)) or np.any(psd < 0):
        raise InputError("PSD values must be finite and >= 0")
    floor_width_hz = floor_width_hz or 40 * resolution_hz
    floor = noise_floor(psd, resolution_hz, floor_width_hz, averages)
    tiny = np.finfo(float).tiny
    snr = 10 * np.log10((psd + tiny) / (floor + tiny))
    f = np.arange(psd.size) * resolution_hz
    idx, _ = scipy.signal.find_peaks(snr, height=min_snr_db)
    idx = idx[(f[idx] >= f_min_hz) & (f[idx] <= (f_max_hz if f_max_hz is not None else f[-1]))]
    idx = idx[(idx > 0) & (idx < psd.size - 1)]
    if idx.size == 0:
        return []
    with warnings.catch_warnings():  # flat-topped bins give zero widths: reported as 0 Hz
        warnings.simplefilter("ignore", RuntimeWarning)   # scipy PeakPropertyWarning
        widths = scipy.signal.peak_widths(psd, idx, rel_height=0.5)[0] * resolution_hz
    out = []
    log_p = np.log(psd + tiny)
    for i, w in zip(idx, widths):
        a, b, c = log_p[i - 1], log_p[i], log_p[i + 1]
        den = a - 2 * b + c
        delta = 0.5 * (a - c) / den if den < 0 else 0.0
        lo, hi = max(0, i - lobe_bins), min(psd.size, i + lobe_bins + 1)
        power = (psd[lo:hi] - floor[lo:hi]).clip(min=0).sum() * resolution_hz
        out.append(Peak(float((i + delta) * resolution_hz), float(w),
                        float(level_db(power)), float(snr[i])))
    out.sort(key=lambda p: -p.snr_db)
    return out[:max_peaks]
