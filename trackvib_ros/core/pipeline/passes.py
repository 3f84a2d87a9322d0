"""Analysis of one completed pass on every channel (the same code live and offline).

For each rail channel: Welch PSD over the pass, passing frequencies and wavelengths,
EN 13231 band RMS, the corrugation risk against a baseline learnt from the first
``baseline_passes`` passes, and the frequency-fixing verdict over the recent passes.
For each support channel, paired with the rail channel nearest a support: H1
transmissibility and coherence (for the twin's refit).
Observations (core.alerts.Alert) for corrugation_risk and resonance conditions, active
or not, so that the alert aggregation can raise and clear them.
"""
from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, field


from .alerts import SEVERITY_ALARM, SEVERITY_OK, SEVERITY_WARNING, Alert
from ..blocks import Channel
from .corrugation import (Baseline, FixingResult, PassAnalysis, Risk, corrugation_risk,
                          frequency_fixing, passing_analysis)
from .pass_stream import CompletedPass
from ..signal.spectra import StreamingWelch, WelchConfig


@dataclass(frozen=True, kw_only=True)
class PassAnalysisConfig:
    segment_length: int = 4096
    f_min_hz: float = 20.0
    f_max_hz: float = 2000.0
    wheel_diameter_m: float = 0.84
    resonance_tolerance: float = 0.1
    min_peak_snr_db: float = 10.0
    risk_warning: float = 0.5
    risk_alarm: float = 0.75
    baseline_passes: int = 3
    fixing_history: int = 20


@dataclass
class ChannelResult:
    channel: str
    analysis: PassAnalysis
    risk: Risk
    fixing: FixingResult


@dataclass
class PassResult:
    completed: CompletedPass
    speed_m_s: float
    speed_source: str            # "axle_spacing", "topic" or "parameter"
    channels: list[ChannelResult] = field(default_factory=list)
    transmissibility: list = field(default_factory=list)   # (rail id, support id, f, H1, coh, K)
    observations: list = field(default_factory=list)       # (Alert, active)
    baseline_learning: bool = False


class PassAnalyser:
    def __init__(self, config: PassAnalysisConfig = PassAnalysisConfig()) -> None:
        self.config = config
        self.baselines: dict[str, Baseline] = {}
        self.history: dict[str, deque] = {}
        self.passes = 0

    def analyse(self, cp: CompletedPass, channels: tuple[Channel, ...], resonances: dict,
                speed_m_s: float | None = None, speed_source: str = "axle_spacing") -> PassResult:
        cfg = self.config
        v = speed_m_s if speed_m_s and math.isfinite(speed_m_s) else cp.speed_m_s
        if not (speed_m_s and math.isfinite(speed_m_s)):
            speed_source = "axle_spacing"
        self.passes += 1
        learning = self.passes <= cfg.baseline_passes
        res = PassResult(cp, v, speed_source, baseline_learning=learning)
        if not (math.isfinite(v) and v > 0):
            return res
        seg = min(cfg.segment_length, 1 << int(math.log2(max(64, cp.samples.shape[1] // 4))))
        wcfg = WelchConfig(sample_rate_hz=cp.sample_rate_hz, segment_length=seg)
        by_id = {c.id: c for c in channels}
        chans = [by_id[i] for i in cp.channel_ids if i in by_id]
        rails = [k for k, c in enumerate(chans) if c.location.is_rail]
        supports = [k for k, c in enumerate(chans) if c.location.is_support]
        # the two-layer model behind the refit sees the rail seat: pair each support channel
        # with the rail channel nearest a support (on the simulated metro bag the rail above
        # the support gives the pad within 0.1 %, the mid-span rail 23 % low)
        near = sorted(rails, key=lambda k: _offset(chans[k]))
        pairs = tuple(zip(near, supports))
        est = StreamingWelch(wcfg, len(chans), pairs)
        est.feed(cp.samples[:len(chans)])
        psd = est.psd()
        f_max = min(cfg.f_max_hz, cp.sample_rate_hz / 2.5)
        for k in rails:
            cid = chans[k].id
            a = passing_analysis(psd[k], wcfg.resolution_hz, v, averages=est.effective_averages,
                                 f_min_hz=cfg.f_min_hz, f_max_hz=f_max,
                                 wheel_diameter_m=cfg.wheel_diameter_m, resonances=resonances,
                                 tolerance=cfg.resonance_tolerance)
            base = self.baselines.setdefault(cid, Baseline())
            hist = self.history.setdefault(cid, deque(maxlen=cfg.fixing_history))
            top = max((p for p in a.peaks if p.snr_db >= cfg.min_peak_snr_db),
                      key=lambda p: p.snr_db, default=None)
            if top:
                hist.append((v, top.frequency_hz))
            fixing = frequency_fixing([h[0] for h in hist], [h[1] for h in hist])
            risk = corrugation_risk(a, base if base.passes else None, resonances, fixing)
            if learning:
                base.learn(a.third_octave_mid_hz, a.third_octave_db)
            res.channels.append(ChannelResult(cid, a, risk, fixing))
            if not learning:
                res.observations += self._observations(cp, cid, v, a, risk, top)
        for n, (i, j) in enumerate(pairs):
            res.transmissibility.append((chans[i].id, chans[j].id, wcfg.frequencies_hz,
                                         est.transmissibility(n), est.coherence(n),
                                         est.effective_averages))
        return res

    def _observations(self, cp, cid, v, a, risk: Risk, top) -> list:
        cfg = self.config
        out = []
        terms = ", ".join(f"{k} {val:.2f}" for k, val in risk.terms.items())
        sev = SEVERITY_ALARM if risk.value >= cfg.risk_alarm else SEVERITY_WARNING
        where = (f": {top.wavelength_m * 1e3:.0f} mm at {top.frequency_hz:.0f} Hz"
                 f"{' near ' + top.nearest_resonance if top and top.nearest_resonance else ''}"
                 f", {v * 3.6:.0f} km/h") if top else ""
        out.append((Alert("corrugation_risk", sev if risk.corrugated else SEVERITY_OK, cid,
                          cp.end_ns, f"corrugation risk {risk.value:.2f} ({terms}){where}",
                          topic="risk", pass_id=cp.pass_id,
                          frequency_hz=top.frequency_hz if top else math.nan,
                          wavelength_m=top.wavelength_m if top else math.nan, speed_m_s=v,
                          value=risk.value, threshold=cfg.risk_warning, unit="1",
                          resonance=top.nearest_resonance if top else "",
                          band=f"1/3-oct {risk.band_hz:.0f} Hz" if math.isfinite(risk.band_hz)
                          else ""), risk.corrugated))
        hit = bool(top and top.nearest_resonance)
        out.append((Alert("resonance", SEVERITY_WARNING if hit else SEVERITY_OK, cid, cp.end_ns,
                          (f"passing frequency {top.frequency_hz:.0f} Hz ({top.wavelength_m * 1e3:.0f}"
                           f" mm at {v * 3.6:.0f} km/h) within {abs(top.frequency_hz / top.nearest_resonance_hz - 1):.0%}"
                           f" of {top.nearest_resonance} at {top.nearest_resonance_hz:.0f} Hz")
                          if hit else "no passing frequency near a model resonance",
                          topic="passing_frequency", pass_id=cp.pass_id,
                          frequency_hz=top.frequency_hz if hit else math.nan,
                          wavelength_m=top.wavelength_m if hit else math.nan, speed_m_s=v,
                          value=top.frequency_hz if hit else math.nan,
                          threshold=top.nearest_resonance_hz if hit else math.nan, unit="Hz",
                          resonance=top.nearest_resonance if hit else ""), hit))
        return out


def _offset(channel: Channel) -> float:
    """Distance of a channel from the nearest support, m (unknown: last)."""
    d = channel.offset_from_support_m
    return abs(d) if math.isfinite(d) else math.inf


def verdict(res: PassResult, ch: ChannelResult) -> str:
    """One-line verdict of a channel's pass: 'baseline learning', 'normal' or 'corrugated',
    with the strongest peak's wavelength, frequency and nearby resonance."""
    if res.baseline_learning:
        return "baseline learning"
    top = ch.analysis.peaks[0] if ch.analysis.peaks else None
    text = "corrugated" if ch.risk.corrugated else "normal"
    if top:
        text += f": {top.wavelength_m * 1e3:.0f} mm at {top.frequency_hz:.0f} Hz"
        if top.nearest_resonance:
            text += f" near {top.nearest_resonance}"
    return text

