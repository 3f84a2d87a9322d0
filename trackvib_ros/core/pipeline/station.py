"""Offline analysis of one station's recording, block by block (bounded memory).

The same core as the live suite: streaming Welch PSDs per channel, IEC 61260-1 band levels
(dB re 1e-6 m/s^2) overall and per ``frame_s`` frame (a band-level spectrogram), pass
detection (PassStream), pass analysis and corrugation risk (PassAnalyser), the twin's
resonances and refit from each pass's transmissibility (Twin), and the observations the
live alerts node would receive. Results are plain, JSON-ready mappings with units in the
key names. Blocks whose rate or channel set changes start a new segment of the record.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..signal.bands import band_rms, band_set
from ..blocks import Block
from ..errors import TrackvibError
from ..signal.levels import level_db
from .passes import PassAnalyser, PassAnalysisConfig, verdict
from .pass_stream import PassStream
from .passby import PassbyConfig
from ..signal.spectra import StreamingWelch, WelchConfig
from ..track.description import Track
from .twin import Twin

SEVERITY = {0: "OK", 1: "INFO", 2: "WARNING", 3: "ALARM"}


@dataclass(frozen=True, kw_only=True)
class StationConfig:
    frame_s: float = 1.0
    resolution_hz: float = 2.0            # PSD bin spacing target (segment = fs / this)
    baseline_passes: int = 3
    speed_m_s: float = 0.0                # > 0: use this speed instead of the axle spacing


def _num(v, nd=4):
    v = float(v)
    return round(v, nd) if math.isfinite(v) else None


class _Segment:
    """Accumulators for one (rate, channel set) stretch of the record."""

    def __init__(self, block: Block, cfg: StationConfig):
        fs = block.sample_rate_hz
        seg = 1 << max(5, int(round(math.log2(fs / cfg.resolution_hz))))
        self.wcfg = WelchConfig(sample_rate_hz=fs, segment_length=seg)
        self.channels = block.channels
        self.psd = StreamingWelch(self.wcfg, len(block.channels))
        self.bands = band_set(max(1.0, 4 * fs / seg), fs / 2.5)
        self.frame_n = max(seg, int(cfg.frame_s * fs))
        self.frame: list[np.ndarray] = []
        self.frame_len = 0
        self.frame_t0 = block.stamp_ns
        self.frames_t_ns: list[int] = []
        self.frames_db: list[np.ndarray] = []
        self.start_ns = block.stamp_ns
        self.end_ns = block.stamp_ns
        self.samples = 0

    def levels_db(self, psd: np.ndarray) -> np.ndarray:
        r = self.wcfg.resolution_hz
        return np.array([level_db(band_rms(psd, r, lo, hi) ** 2) for lo, hi in
                         zip(self.bands.lower_hz, self.bands.upper_hz)]).T

    def feed(self, block: Block) -> None:
        x = block.samples.astype(np.float64)
        self.samples += x.shape[1]
        self.end_ns = block.stamp_ns + round(x.shape[1] * 1e9 / block.sample_rate_hz)
        self.psd.feed(x)
        self.frame.append(x)
        self.frame_len += x.shape[1]
        if self.frame_len >= self.frame_n:
            data = np.hstack(self.frame)
            est = StreamingWelch(self.wcfg, data.shape[0])
            est.feed(data)
            if est.segments:
                self.frames_t_ns.append(self.frame_t0)
                self.frames_db.append(self.levels_db(est.psd()))
            self.frame, self.frame_len = [], 0
            self.frame_t0 = self.end_ns

    def result(self) -> dict:
        out = {"start_ns": self.start_ns, "end_ns": self.end_ns,
               "duration_s": _num((self.end_ns - self.start_ns) * 1e-9, 3),
               "sample_rate_hz": self.wcfg.sample_rate_hz,
               "channels": [{"id": c.id, "location": c.location.name.lower(),
                             "position_m": _num(c.position_m),
                             "offset_from_support_m": _num(c.offset_from_support_m)}
                            for c in self.channels],
               "band_mid_hz": [_num(f, 2) for f in self.bands.mid_hz],
               "band_labels": self.bands.labels}
        if not self.psd.segments:
            out["note"] = "shorter than one PSD segment: no spectra"
            return out
        psd = self.psd.psd()
        out["psd_resolution_hz"] = self.wcfg.resolution_hz
        out["psd_m2_s4_per_hz"] = {c.id: [float(v) for v in psd[i]]
                                   for i, c in enumerate(self.channels)}
        lv = self.levels_db(psd)
        out["band_levels_db_re_1e-6_m_s2"] = {c.id: [_num(v, 2) for v in lv[i]]
                                              for i, c in enumerate(self.channels)}
        out["rms_m_s2"] = {c.id: _num(math.sqrt(float(np.sum(psd[i])) *
                                                self.wcfg.resolution_hz), 5)
                           for i, c in enumerate(self.channels)}
        out["spectrogram"] = {"frame_start_ns": self.frames_t_ns,
                              "levels_db_re_1e-6_m_s2": {
                                  c.id: [[_num(v, 1) for v in fr[i]] for fr in self.frames_db]
                                  for i, c in enumerate(self.channels)}}
        return out


class StationAnalysis:
    """Feed the Blocks of one station in time order; ``result()`` at the end."""

    def __init__(self, station: str, track: Track | None, config: StationConfig = StationConfig()):
        self.station = station
        self.config = config
        self.twin = Twin(track) if track is not None else None
        self.stream = PassStream(PassbyConfig())
        self.analyser = PassAnalyser(PassAnalysisConfig(baseline_passes=config.baseline_passes))
        self.segments: list[_Segment] = []
        self.passes, self.reports, self.fits, self.observations = [], [], [], []
        self.blocks = 0
        self.rejected: dict[str, int] = {}
        self._last_stamp = None
        self.topic_speed_m_s = math.nan

    def set_speed(self, speed_m_s: float) -> None:
        """A measured train speed (m/s) for the passes that follow (the speed topic)."""
        if math.isfinite(speed_m_s) and speed_m_s > 0:
            self.topic_speed_m_s = speed_m_s

    def feed(self, block: Block) -> None:
        if self._last_stamp is not None and block.stamp_ns <= self._last_stamp:
            self.rejected["out_of_order"] = self.rejected.get("out_of_order", 0) + 1
            return
        if not np.all(np.isfinite(block.samples)):
            self.rejected["non_finite"] = self.rejected.get("non_finite", 0) + 1
            return
        self._last_stamp = block.stamp_ns
        self.blocks += 1
        seg = self.segments[-1] if self.segments else None
        if seg is None or seg.channels != block.channels or \
                seg.wcfg.sample_rate_hz != block.sample_rate_hz:
            seg = _Segment(block, self.config)
            self.segments.append(seg)
        seg.feed(block)
        rails = [i for i, c in enumerate(block.channels) if c.location.is_rail]
        if rails:
            for cp in self.stream.feed(block, reference=rails[0]):
                self._pass(cp, block.channels)

    def _pass(self, cp, channels) -> None:
        res_hz = self.twin.resonances if self.twin else {}
        if self.config.speed_m_s:
            speed, source = self.config.speed_m_s, "parameter"
        elif math.isfinite(self.topic_speed_m_s):
            speed, source = self.topic_speed_m_s, "topic"
        else:
            speed, source = None, "axle_spacing"
        res = self.analyser.analyse(cp, channels, res_hz, speed, source)
        self.passes.append({"pass_id": cp.pass_id, "start_ns": cp.start_ns, "end_ns": cp.end_ns,
                            "speed_m_s": _num(res.speed_m_s), "speed_source": res.speed_source,
                            "axles": len(cp.axle_times_ns)})
        for ch in res.channels:
            a, risk = ch.analysis, ch.risk
            self.reports.append({
                "pass_id": cp.pass_id, "channel": ch.channel, "risk": _num(risk.value, 3),
                "risk_terms": {k: _num(v, 3) for k, v in risk.terms.items()},
                "verdict": verdict(res, ch), "mechanism": ch.fixing.mechanism,
                "peaks": [{"frequency_hz": _num(p.frequency_hz, 2),
                           "wavelength_mm": _num(p.wavelength_m * 1e3, 2),
                           "level_db_re_1e-6_m_s2": _num(p.level_db, 2),
                           "snr_db": _num(p.snr_db, 1),
                           "nearest_resonance": p.nearest_resonance} for p in a.peaks],
                "wavelength_bands": [{"lower_mm": _num(lo * 1e3, 1), "upper_mm": _num(hi * 1e3, 1),
                                      "rms_m_s2": _num(v, 5)} for lo, hi, v in
                                     zip(a.band_lower_m, a.band_upper_m, a.band_rms_m_s2)],
                "third_octave_mid_hz": [_num(f, 2) for f in a.third_octave_mid_hz],
                "third_octave_db_re_1e-6_m_s2": [_num(v, 2) for v in a.third_octave_db]})
        self.observations += [self._obs(al, act) for al, act in res.observations]
        if self.twin and self.twin.can_refit:
            for rail, sup, f, h1, coh, _ in res.transmissibility:
                try:
                    obs = self.twin.refit(f, h1, coh, cp.end_ns, f"{rail}->{sup}", cp.pass_id)
                except TrackvibError as exc:
                    self.fits.append({"pass_id": cp.pass_id, "error": str(exc)})
                    continue
                self.fits.append({"pass_id": cp.pass_id, "pair": f"{rail}->{sup}",
                                  "parameters": [{"name": n, "value": _num(v, 1),
                                                  "std": _num(s, 1), "unit": u}
                                                 for n, v, s, u in self.twin.parameters()]})
                self.observations += [self._obs(al, act) for al, act in obs]

    @staticmethod
    def _obs(alert, active: bool) -> dict:
        return {"stamp_ns": alert.stamp_ns, "kind": alert.kind, "active": bool(active),
                "severity": SEVERITY.get(alert.severity, alert.severity) if active else "OK",
                "source": alert.source, "pass_id": alert.pass_id, "reason": alert.reason,
                "frequency_hz": _num(alert.frequency_hz, 2),
                "wavelength_m": _num(alert.wavelength_m, 5), "speed_m_s": _num(alert.speed_m_s)}

    def result(self) -> dict:
        return {"station": self.station, "blocks": self.blocks, "rejected_blocks": self.rejected,
                "segments": [s.result() for s in self.segments], "passes": self.passes,
                "corrugation_reports": self.reports, "model_fits": self.fits,
                "resonances_hz": {k: _num(v, 2) for k, v in
                                  (self.twin.resonances.items() if self.twin else [])},
                "alerts": self.observations}
