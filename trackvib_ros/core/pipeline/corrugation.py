"""Passing-frequency analysis, wavelength bands, frequency fixing and corrugation risk.

Brief, section 3: a periodic irregularity of wavelength lambda excites the contact at the
passing frequency f = v / lambda, so a pass-by peak at f and speed v points to
lambda = v / f; an order-n polygon on a wheel of diameter D gives n = pi D f / v.
Wavelength bands (EN 13231-3:2006 grinding acceptance): 10-30, 30-100, 100-300,
300-1000 mm; the RMS of a band is the acceleration RMS between v / lambda_max and
v / lambda_min (bounded by the analysed frequency range).

Frequency fixing (Grassie): over passes at different speeds fit log f = a + beta log v
by least squares. beta = 0: the frequency is fixed (a resonance that can grow
corrugation); beta = 1: the wavelength is fixed (an irregularity already on the rail or
wheel). The verdict needs the 95 % interval of beta within a margin of 0 or of 1.

Corrugation risk (explainable, 0-1): the weighted mean of terms, each reported:
  tonal_excess  (weight 2) the strongest tonal peak's own power (floor removed) over the
                baseline level of the 1/3-octave band that holds it, logistic around 8 dB
                (width 1.5 dB): a tone growing out of the normal level of its band;
  tonality      SNR (dB) of that peak over the local floor, logistic around 15 dB;
  coincidence   1 when that peak lies within ``tolerance`` of a model resonance, else 0
                (left out when no model resonances are given);
  fixing        the frequency-fixing verdict's confidence when it is "fixed_frequency".
The 8 dB midpoint and the use of the peak's own power (not the whole band level) were
chosen on the Soochow measurements, whose normal sections show broadband rises of 7-11 dB
without a tone (so a band-level term alone flagged them).
"""
from __future__ import annotations

import enum
import math
from dataclasses import dataclass, field

import numpy as np
import scipy.stats

from ..signal.bands import PsdBandIntegrator, analysis_bands, band_rms
from ..errors import InputError
from ..signal.levels import level_db
from ..signal.peaks import Peak, find_peaks
from ..signal.spectra import StreamingWelch, WelchConfig, check_finite, segment_length_for

EN13231_BANDS_M = ((0.010, 0.030), (0.030, 0.100), (0.100, 0.300), (0.300, 1.000))
TONAL_EXCESS_MID_DB = 8.0
#: Absolute floor of a tone, dB re 1e-6 m/s^2 (1e-4 m/s^2 RMS, below the self-noise of
#: trackside accelerometers); the corrugation tones of the Soochow and simulated data
#: stand 60-90 dB above it.
MIN_TONE_LEVEL_DB = 40.0
WEIGHTS = {"tonal_excess": 2.0, "tonality": 1.0, "coincidence": 1.0, "fixing": 1.0}


@dataclass(frozen=True)
class WavelengthPeak:
    frequency_hz: float
    wavelength_m: float
    level_db: float
    snr_db: float
    width_hz: float
    polygon_order: float
    nearest_resonance: str = ""
    nearest_resonance_hz: float = float("nan")


@dataclass(frozen=True)
class PassAnalysis:
    speed_m_s: float
    peaks: tuple[WavelengthPeak, ...]
    band_lower_m: tuple[float, ...]
    band_upper_m: tuple[float, ...]
    band_rms_m_s2: tuple[float, ...]
    third_octave_mid_hz: np.ndarray = field(repr=False)
    third_octave_db: np.ndarray = field(repr=False)


def passing_analysis(psd, resolution_hz: float, speed_m_s: float, *, averages: float = 1.0,
                     f_min_hz: float = 20.0, f_max_hz: float | None = None,
                     wheel_diameter_m: float = 0.84, resonances: dict | None = None,
                     tolerance: float = 0.1, max_peaks: int = 5,
                     polygon_max_hz: float = 100.0) -> PassAnalysis:
    """Peaks with wavelengths, EN 13231 band RMS and 1/3-octave levels of a pass PSD.

    A speed of NaN means unknown: the peaks, levels and resonance proximity are given in
    frequency, and every wavelength, polygon order and wavelength-band RMS is NaN.
    """
    if not (math.isnan(speed_m_s) or (math.isfinite(speed_m_s) and speed_m_s > 0)):
        raise InputError(f"speed must be finite and > 0 m/s (or NaN: unknown), got {speed_m_s}")
    psd = np.asarray(psd, dtype=float)
    nyq = (psd.size - 1) * resolution_hz
    f_max_hz = min(f_max_hz or nyq, nyq)
    found = find_peaks(psd, resolution_hz, averages=averages, f_min_hz=f_min_hz,
                       f_max_hz=f_max_hz, max_peaks=max_peaks)
    peaks = tuple(_wavelength_peak(p, speed_m_s, wheel_diameter_m, resonances or {}, tolerance,
                                   polygon_max_hz) for p in found)
    lo_m, hi_m, rms_b = [], [], []
    for lam_lo, lam_hi in EN13231_BANDS_M:
        f_lo, f_hi = max(speed_m_s / lam_hi, f_min_hz), min(speed_m_s / lam_lo, f_max_hz)
        lo_m.append(lam_lo)
        hi_m.append(lam_hi)
        rms_b.append(float(band_rms(psd, resolution_hz, f_lo, f_hi)) if f_hi > f_lo
                     else math.nan)      # (NaN speed: the comparison is False)
    bands = analysis_bands(max(f_min_hz, 10.0), f_max_hz, f_max_hz)
    ms = PsdBandIntegrator(bands, resolution_hz, psd.size).mean_square(psd)
    return PassAnalysis(speed_m_s, peaks, tuple(lo_m), tuple(hi_m), tuple(rms_b),
                        bands.mid_hz, level_db(ms))


def _wavelength_peak(p: Peak, v: float, d: float, resonances: dict, tol: float,
                     polygon_max_hz: float) -> WavelengthPeak:
    name, f_res = "", math.nan
    if resonances:
        name, f_res = min(resonances.items(), key=lambda kv: abs(math.log(p.frequency_hz / kv[1])))
        if abs(p.frequency_hz / f_res - 1) > tol:
            name, f_res = "", math.nan
    order = math.pi * d * p.frequency_hz / v if p.frequency_hz <= polygon_max_hz else math.nan
    return WavelengthPeak(p.frequency_hz, v / p.frequency_hz, p.level_db, p.snr_db, p.width_hz,
                          order, name, f_res)


class Mechanism(str, enum.Enum):
    """Frequency-fixing verdict (values as trackvib_msgs/CorrugationReport MECHANISM_*)."""

    UNKNOWN = "unknown"
    FIXED_FREQUENCY = "fixed_frequency"
    FIXED_WAVELENGTH = "fixed_wavelength"


@dataclass(frozen=True)
class FixingResult:
    mechanism: Mechanism
    exponent: float           # beta in f ~ v^beta
    exponent_ci95: tuple[float, float]
    confidence: float         # 0-1
    passes: int


def frequency_fixing(speeds_m_s, frequencies_hz, min_speed_ratio: float = 1.2,
                     margin: float = 0.25) -> FixingResult:
    """Tell fixed frequency from fixed wavelength over passes at different speeds.

    A verdict needs the 95 % interval of beta inside (target - margin, target + margin)
    with target 0 or 1 (an equivalence test: a statistically significant but tiny slope,
    such as estimator drift, still counts as fixed). Confidence: 1 minus the interval's
    farthest distance from the target over ``margin``.
    """
    v = np.asarray(speeds_m_s, dtype=float)
    f = np.asarray(frequencies_hz, dtype=float)
    ok = np.isfinite(v) & np.isfinite(f) & (v > 0) & (f > 0)
    v, f = v[ok], f[ok]
    if v.size < 3 or v.max() / v.min() < min_speed_ratio:
        return FixingResult(Mechanism.UNKNOWN, math.nan, (math.nan, math.nan), 0.0, int(v.size))
    res = scipy.stats.linregress(np.log(v), np.log(f))
    t = scipy.stats.t.ppf(0.975, v.size - 2)
    lo, hi = float(res.slope - t * res.stderr), float(res.slope + t * res.stderr)
    for mech, target in ((Mechanism.FIXED_FREQUENCY, 0.0), (Mechanism.FIXED_WAVELENGTH, 1.0)):
        far = max(abs(lo - target), abs(hi - target))
        if far < margin:
            return FixingResult(mech, float(res.slope), (lo, hi), 1.0 - far / margin, int(v.size))
    return FixingResult(Mechanism.UNKNOWN, float(res.slope), (lo, hi), 0.0, int(v.size))


@dataclass
class Baseline:
    """Normal 1/3-octave levels (dB re 1e-6 m/s^2) learnt from known-good passes.

    Bands a pass could not resolve (NaN) are left out of that band's mean, never counted
    as 0 dB.
    """

    mid_hz: np.ndarray | None = None
    sum_db: np.ndarray | None = None
    count: np.ndarray | None = None
    passes: int = 0

    def learn(self, mid_hz: np.ndarray, levels_db: np.ndarray) -> None:
        levels = np.asarray(levels_db, dtype=float)
        if self.mid_hz is None:
            self.mid_hz = np.asarray(mid_hz, dtype=float)
            self.sum_db = np.zeros_like(self.mid_hz)
            self.count = np.zeros(self.mid_hz.size, dtype=int)
        if len(mid_hz) != len(self.mid_hz) or not np.allclose(mid_hz, self.mid_hz):
            raise InputError("baseline passes must share their 1/3-octave bands")
        ok = np.isfinite(levels)
        self.sum_db[ok] += levels[ok]
        self.count[ok] += 1
        self.passes += 1

    def mean_db(self) -> np.ndarray:
        if not self.passes:
            raise InputError("no baseline pass learnt yet")
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.where(self.count > 0, self.sum_db / np.maximum(self.count, 1), np.nan)

    def level_at(self, f_hz: float) -> tuple[float, float]:
        """(baseline level dB, band mid Hz) of the band that holds ``f_hz`` (NaN: no data)."""
        i = int(np.argmin(np.abs(np.log(self.mid_hz / f_hz))))
        return float(self.mean_db()[i]), float(self.mid_hz[i])


@dataclass(frozen=True)
class Risk:
    """The graded risk (0-1), its terms, the term that drives it and the 1/3-octave band
    (mid Hz) of the peak judged; whether it makes a rail 'corrugated' is the pass stage's
    ``risk_warning`` decision."""

    value: float
    terms: dict
    driver: str
    band_hz: float


def _logistic(x: float, mid: float, width: float) -> float:
    return float(1 / (1 + math.exp(-(x - mid) / width)))


def corrugation_risk(analysis: PassAnalysis, baseline: Baseline | None = None,
                     resonances: dict | None = None, fixing: FixingResult | None = None,
                     corrugation_range_hz: tuple = (50.0, 1500.0),
                     min_tone_level_db: float = MIN_TONE_LEVEL_DB) -> Risk:
    """Graded, explainable corrugation risk of one pass (see module docstring). A peak
    counts as a tone only at or above ``min_tone_level_db`` (dB re 1e-6 m/s^2) as well as
    above its local floor: a tone of 1e-10 m/s^2 in a column that holds no acceleration
    is no corrugation."""
    lo, hi = corrugation_range_hz
    cands = [p for p in analysis.peaks
             if lo <= p.frequency_hz <= hi and p.level_db >= min_tone_level_db]
    top = max(cands, key=lambda p: p.snr_db, default=None)
    terms = {}
    band_hz = top.frequency_hz if top else math.nan
    if baseline is not None and baseline.passes:
        excess = 0.0
        if top:
            base, band_hz = baseline.level_at(top.frequency_hz)
            if math.isfinite(base):
                excess = top.level_db - base
        terms["tonal_excess"] = _logistic(excess, TONAL_EXCESS_MID_DB, 1.5)
    terms["tonality"] = _logistic(top.snr_db if top else 0.0, 15.0, 3.0)
    if resonances:          # without a model the coincidence is unknown, not absent
        terms["coincidence"] = 1.0 if top and top.nearest_resonance else 0.0
    if fixing is not None and fixing.mechanism is not Mechanism.UNKNOWN:
        terms["fixing"] = fixing.confidence if fixing.mechanism is Mechanism.FIXED_FREQUENCY \
            else 0.0
    value = sum(WEIGHTS[k] * v for k, v in terms.items()) / sum(WEIGHTS[k] for k in terms)
    driver = max(terms, key=lambda k: WEIGHTS[k] * terms[k])
    return Risk(float(value), terms, driver, band_hz)


def analyse_record(samples, sample_rate_hz: float, speed_m_s: float,
                   segment_length: int | None = None, resonances: dict | None = None,
                   **kwargs) -> PassAnalysis:
    """passing_analysis of a whole 1-D record (m/s^2): Welch PSD with at least 6 segments
    (50 % overlap) of a power-of-two length, then peaks, wavelengths and bands."""
    x = check_finite(np.asarray(samples)).ravel()
    if segment_length is None:
        segment_length = segment_length_for(x.size, min_segments=6)
    cfg = WelchConfig(sample_rate_hz=sample_rate_hz, segment_length=segment_length)
    if x.size < segment_length:
        raise InputError(f"{x.size} samples; need at least {segment_length}")
    est = StreamingWelch(cfg, 1)
    est.feed(x[np.newaxis])
    return passing_analysis(est.psd()[0], cfg.resolution_hz, speed_m_s,
                            averages=est.effective_averages, resonances=resonances, **kwargs)


@dataclass(frozen=True)
class RecordVerdict:
    """One channel of one recording judged against the baseline: ``corrugated`` when the
    risk reaches ``risk_warning`` (the pass stage's rule)."""

    file: str
    channel: str
    speed_m_s: float
    analysis: PassAnalysis
    risk: Risk
    corrugated: bool


def judge_records(records, sample_rate_hz: float, baseline_records=(), *,
                  resonances: dict | None = None, segment_length: int | None = None,
                  risk_warning: float = 0.5, min_tone_level_db: float = MIN_TONE_LEVEL_DB
                  ) -> tuple[Baseline, list[RecordVerdict]]:
    """Corrugation verdicts of whole recordings.

    ``records`` and ``baseline_records`` hold (file, channel, samples m/s^2, speed m/s);
    the baseline records (known-normal sections) are learnt first as the normal
    1/3-octave levels. Returns the baseline and one verdict per record.
    """
    baseline = Baseline()
    for _, _, x, v in baseline_records:
        a = analyse_record(x, sample_rate_hz, v, segment_length)
        baseline.learn(a.third_octave_mid_hz, a.third_octave_db)
    out = []
    for file, channel, x, v in records:
        a = analyse_record(x, sample_rate_hz, v, segment_length, resonances)
        risk = corrugation_risk(a, baseline if baseline.passes else None, resonances,
                                min_tone_level_db=min_tone_level_db)
        out.append(RecordVerdict(str(file), channel, v, a, risk, risk.value >= risk_warning))
    return baseline, out
