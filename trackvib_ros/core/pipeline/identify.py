"""Online identification of pad and foundation parameters, and drift detection.

Rail/sleeper transmissibility (brief, section 4, "online identification"). With the
sleeper (per rail seat) a rigid mass m_s between pad (k_p, c_p) and foundation (k_b, c_b),
    T(w) = X_s / X_r = (k_p + i w c_p) / (k_p + i w c_p + k_b + i w c_b - m_s w^2),
which needs no knowledge of the wheel force. Rearranged,
    (1 - T)(k_p + i w c_p) - T (k_b + i w c_b) = -T m_s w^2,
is linear in (k_p, c_p, k_b, c_b): real and imaginary parts at every frequency give a
weighted linear least-squares problem, weights gamma^2 / (1 - gamma^2) (the inverse of the
relative variance of H1 per average, J. S. Bendat, A. G. Piersol, Random Data, 4th ed.,
eq. 9.90), with the parameter covariance sigma^2 (A^T W A)^-1.

Drift: a two-sided CUSUM (E. S. Page, Biometrika 41 (1954) 100-115) on log k_p against a
baseline learnt from the first ``baseline_fits`` fits, slack 0.5 sigma, alarm at h sigma.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..errors import InputError


@dataclass(frozen=True)
class SupportFit:
    pad_stiffness_n_m: float
    pad_damping_n_s_m: float
    foundation_stiffness_n_m: float
    foundation_damping_n_s_m: float
    std: tuple[float, float, float, float]
    r_squared: float
    points: int

    @property
    def values(self) -> tuple[float, float, float, float]:
        return (self.pad_stiffness_n_m, self.pad_damping_n_s_m, self.foundation_stiffness_n_m,
                self.foundation_damping_n_s_m)


NAMES = ("support.pad_stiffness_n_m", "support.pad_damping_n_s_m",
         "foundation.stiffness_n_m", "foundation.damping_n_s_m")
UNITS = ("N/m", "N s/m", "N/m", "N s/m")


def fit_support(frequencies_hz, transmissibility, coherence, sleeper_mass_kg: float,
                f_min_hz: float = 20.0, f_max_hz: float = 600.0,
                min_coherence: float = 0.6) -> SupportFit:
    """Fit pad and foundation stiffness and damping to a measured rail->sleeper H1."""
    f = np.asarray(frequencies_hz, dtype=float)
    t = np.asarray(transmissibility, dtype=complex)
    g = np.asarray(coherence, dtype=float)
    use = (f >= f_min_hz) & (f <= f_max_hz) & np.isfinite(t) & np.isfinite(g) & \
        (g >= min_coherence) & (g < 1)
    if use.sum() < 8:
        raise InputError(f"only {int(use.sum())} usable frequencies (coherence >= "
                         f"{min_coherence} in {f_min_hz}-{f_max_hz} Hz); need 8")
    w = 2 * np.pi * f[use]
    t = t[use]
    wt = np.sqrt(g[use] / (1 - g[use]))
    cols = np.stack([1 - t, 1j * w * (1 - t), -t, -1j * w * t], axis=1)
    rhs = -t * sleeper_mass_kg * w * w
    a = np.concatenate([cols.real, cols.imag]) * np.concatenate([wt, wt])[:, None]
    b = np.concatenate([rhs.real, rhs.imag]) * np.concatenate([wt, wt])
    scale = np.abs(a).max(axis=0)
    theta_s, *_ = np.linalg.lstsq(a / scale, b, rcond=None)
    theta = theta_s / scale
    resid = b - a @ theta
    dof = max(1, b.size - 4)
    sigma2 = float(resid @ resid) / dof
    cov = sigma2 * np.linalg.pinv((a / scale).T @ (a / scale)) / np.outer(scale, scale)
    std = tuple(float(math.sqrt(max(c, 0.0))) for c in np.diag(cov))
    total = float(((b - b.mean()) ** 2).sum()) or 1.0
    r2 = 1 - float(resid @ resid) / total
    k_p, c_p, k_b, c_b = (float(v) for v in theta)
    return SupportFit(k_p, c_p, k_b, c_b, std, r2, int(use.sum()))  # type: ignore[arg-type]


@dataclass
class Cusum:
    """Two-sided CUSUM on log(value) with a learnt baseline."""

    baseline_fits: int = 10
    slack_sigma: float = 0.5
    alarm_sigma: float = 5.0
    min_sigma: float = 0.01             # relative; floor for a too-quiet baseline
    history: list = field(default_factory=list)
    up: float = 0.0
    down: float = 0.0

    @property
    def learning(self) -> bool:
        return len(self.history) < self.baseline_fits

    def update(self, value: float) -> tuple[bool, float]:
        """Add a fit; returns (alarm, relative change of the value against the baseline)."""
        if not (math.isfinite(value) and value > 0):
            raise InputError(f"CUSUM needs a positive finite value, got {value}")
        x = math.log(value)
        if self.learning:
            self.history.append(x)
            return False, 0.0
        mu = float(np.mean(self.history))
        sd = max(float(np.std(self.history, ddof=1)), self.min_sigma)
        z = (x - mu) / sd
        self.up = max(0.0, self.up + z - self.slack_sigma)
        self.down = max(0.0, self.down - z - self.slack_sigma)
        return (self.up > self.alarm_sigma or self.down > self.alarm_sigma,
                math.exp(x - mu) - 1)

    def reset(self) -> None:
        self.up = self.down = 0.0
