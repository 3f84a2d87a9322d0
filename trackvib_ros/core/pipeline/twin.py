"""The online twin: a track model, its resonance table, per-pass refits and drift watch.

``refit`` fits pad and foundation stiffness and damping to a pass's rail->sleeper
transmissibility (identify.fit_support), moves the model to the fitted values (so its
resonances follow the track), and feeds the pad stiffness to a CUSUM; a drift is a
pad_drift observation naming the change in percent. Tracks without a sleeper (rigid
base, second beam) are not refitted from transmissibility (no sleeper channel model).
"""
from __future__ import annotations

import dataclasses
import math

from .alerts import SEVERITY_ALARM, SEVERITY_OK, Alert
from ..errors import InputError
from .identify import NAMES, UNITS, Cusum, SupportFit, fit_support
from ..track.description import Foundation, Support, Track
from ..track.periodic import PeriodicResult, analyse
from ..track.resonances import Resonance, resonance_table


class Twin:
    def __init__(self, track: Track, fmax_hz: float = 1500.0, baseline_fits: int = 10,
                 alarm_sigma: float = 5.0) -> None:
        self.fmax_hz = fmax_hz
        self.drift = Cusum(baseline_fits=baseline_fits, alarm_sigma=alarm_sigma)
        self.fits = 0
        self.last_fit: SupportFit | None = None
        self.set_track(track)

    def set_track(self, track: Track) -> None:
        self.track = track
        self.periodic: PeriodicResult = analyse(track, self.fmax_hz)
        self.table: list[Resonance] = resonance_table(track, self.fmax_hz, self.periodic)

    @property
    def resonances(self) -> dict[str, float]:
        return {r.name: r.frequency_hz for r in self.table}

    @property
    def can_refit(self) -> bool:
        return self.track.sleeper is not None

    def parameters(self) -> list[tuple[str, float, float, str]]:
        """(name, value, std, unit) of the fitted parameters (std NaN before a fit)."""
        t = self.track
        values = (t.support.pad_stiffness_n_m, t.support.pad_damping_n_s_m,
                  t.foundation.stiffness_n_m if t.foundation else math.nan,
                  t.foundation.damping_n_s_m if t.foundation else math.nan)
        std = self.last_fit.std if self.last_fit else (math.nan,) * 4
        return list(zip(NAMES, values, std, UNITS))

    def refit(self, frequencies_hz, h1, coherence, stamp_ns: int, source: str,
              pass_id: int = 0) -> list:
        """Fit, update the model, watch drift; returns observations [(Alert, active)]."""
        if not self.can_refit:
            raise InputError("this track has no sleeper: no transmissibility refit")
        fit = fit_support(frequencies_hz, h1, coherence, self.track.sleeper.mass_kg)
        if not all(math.isfinite(v) and v > 0 for v in (fit.pad_stiffness_n_m,
                                                          fit.foundation_stiffness_n_m)):
            raise InputError(f"fit gave non-physical stiffness {fit.values}")
        self.last_fit = fit
        self.fits += 1
        sup = dataclasses.replace(self.track.support, pad_stiffness_n_m=fit.pad_stiffness_n_m,
                                  pad_damping_n_s_m=max(fit.pad_damping_n_s_m, 0.0),
                                  pad_loss_factor=0.0)
        fnd = dataclasses.replace(self.track.foundation,
                                  stiffness_n_m=fit.foundation_stiffness_n_m,
                                  damping_n_s_m=max(fit.foundation_damping_n_s_m, 0.0),
                                  loss_factor=0.0)
        self.set_track(dataclasses.replace(self.track, support=_valid(sup, Support),
                                           foundation=_valid(fnd, Foundation)))
        alarm, change = self.drift.update(fit.pad_stiffness_n_m)
        if self.drift.learning:
            return []
        reason = (f"pad stiffness {fit.pad_stiffness_n_m / 1e6:.1f} MN/m, {change:+.0%} against "
                  f"the baseline of {len(self.drift.history)} passes")
        return [(Alert("pad_drift", SEVERITY_ALARM if alarm else SEVERITY_OK, source, stamp_ns,
                       ("pads " + ("hardened" if change > 0 else "softened") + ": " + reason)
                       if alarm else reason, topic="pad_stiffness", pass_id=pass_id,
                       value=fit.pad_stiffness_n_m, threshold=self.drift.alarm_sigma,
                       unit="N/m", resonance="rail_on_pad"), alarm)]


def _valid(obj, cls):
    return cls(**{f.name: getattr(obj, f.name) for f in dataclasses.fields(cls)})
