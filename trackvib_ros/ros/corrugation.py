"""corrugation: streaming pass detection, passing frequencies, corrugation reports.

Subscribes ``blocks``, ``speed`` (std_msgs/Float64, m/s, optional) and ``model_state``
(the twin's resonances); publishes ``passby``, ``corrugation``, the pass's rail->sleeper
H1 and coherence on ``pass_transmissibility`` (for the twin's refit) and ``observations``.
"""
from __future__ import annotations

import math

from std_msgs.msg import Float64
from trackvib_msgs.msg import (AccelerationBlock, Alert as AlertMsg, CorrugationReport, PassBy,
                               SpectralPeak, Spectrum, TrackModelState)

from ..core.pipeline.passes import PassAnalyser, PassAnalysisConfig, verdict
from ..core.pipeline.pass_stream import PassStream
from ..core.pipeline.passby import PassbyConfig
from ..core.signal.spectra import WelchConfig
from .conversions import (alert_to_msg, block_from_msg, float32_array, float64_array, header,
                          ns_to_time, spectrum_to_msg)
from .params import ParamNode, ParamSpec
from .qos import events_qos, latched_qos, stream_qos

SPECS = [
    ParamSpec("speed_source", "axles", "Train speed from the axle spacing, the speed topic, "
              "or the speed_m_s parameter.", choices=("axles", "topic", "parameter")),
    ParamSpec("speed_m_s", 0.0, "Train speed when speed_source is 'parameter', m/s.", 0.0, 150.0),
    ParamSpec("bogie_wheelbase_m", 2.5, "Bogie wheelbase for the axle-spacing speed, m.",
              0.5, 5.0),
    ParamSpec("threshold_db", 10.0, "Pass-by: envelope above the ambient level by, dB.",
              1.0, 60.0),
    ParamSpec("merge_gap_s", 2.0, "Quiet gaps shorter than this belong to the same train, s.",
              0.1, 60.0),
    ParamSpec("max_buffer_s", 90.0, "Longest stretch of data kept for a pass, s (read-only).",
              5.0, 3600.0, read_only=True),
    ParamSpec("wheel_diameter_m", 0.84, "Wheel diameter for polygon orders, m.", 0.3, 1.5),
    ParamSpec("resonance_tolerance", 0.1, "Relative distance to a model resonance that counts "
              "as coincident.", 0.001, 0.5),
    ParamSpec("risk_warning", 0.5, "Corrugation risk of a warning.", 0.0, 1.0),
    ParamSpec("risk_alarm", 0.75, "Corrugation risk of an alarm.", 0.0, 1.0),
    ParamSpec("baseline_passes", 3, "The first passes are learnt as the normal baseline.",
              0, 10000),
    ParamSpec("queue_depth", 200, "History depth of the block subscription.", 10, 100000,
              read_only=True),
    ParamSpec("reliable", False, "Reliable instead of best-effort stream QoS.", read_only=True),
]


class CorrugationNode(ParamNode):
    def __init__(self, **kwargs):
        super().__init__("corrugation", **kwargs)
        self.declare_specs(SPECS)
        qos = stream_qos(self.p["queue_depth"], self.p["reliable"])
        self.pub_pass = self.create_publisher(PassBy, "passby", events_qos())
        self.pub_report = self.create_publisher(CorrugationReport, "corrugation", events_qos())
        self.pub_tr = self.create_publisher(Spectrum, "pass_transmissibility", events_qos())
        self.pub_obs = self.create_publisher(AlertMsg, "observations", events_qos())
        self.create_subscription(AccelerationBlock, "blocks", self.on_block, qos)
        self.create_subscription(Float64, "speed", self.on_speed, events_qos(10))
        self.create_subscription(TrackModelState, "model_state", self.on_model, latched_qos())
        self.streams: dict[str, PassStream] = {}
        self.analysers: dict[str, PassAnalyser] = {}
        self.channels: dict[str, tuple] = {}
        self.resonances: dict[str, float] = {}
        self.topic_speed = math.nan
        self.passes = 0

    def check_update(self, name, value):
        if name == "risk_warning" and value > self.p["risk_alarm"] or \
                name == "risk_alarm" and value < self.p["risk_warning"]:
            return "risk_warning must not exceed risk_alarm"
        return None

    def on_params_changed(self, names):
        for s in self.streams.values():
            s.config = self._passby_config()
        for a in self.analysers.values():
            a.config = self._analysis_config()

    def _passby_config(self) -> PassbyConfig:
        return PassbyConfig(threshold_db=self.p["threshold_db"], merge_gap_s=self.p["merge_gap_s"],
                            bogie_wheelbase_m=self.p["bogie_wheelbase_m"])

    def _analysis_config(self) -> PassAnalysisConfig:
        return PassAnalysisConfig(wheel_diameter_m=self.p["wheel_diameter_m"],
                                  resonance_tolerance=self.p["resonance_tolerance"],
                                  risk_warning=self.p["risk_warning"],
                                  risk_alarm=self.p["risk_alarm"],
                                  baseline_passes=self.p["baseline_passes"])

    def on_speed(self, msg: Float64) -> None:
        self.topic_speed = float(msg.data)

    def on_model(self, msg: TrackModelState) -> None:
        self.resonances = {r.name: r.frequency_hz for r in msg.resonances
                           if not r.name.startswith("wheelset_mode")}

    def on_block(self, msg: AccelerationBlock) -> None:
        block = block_from_msg(msg)
        rails = [i for i, c in enumerate(block.channels) if c.location.is_rail]
        if not rails:
            return
        st = block.station_id
        if st not in self.streams:
            self.streams[st] = PassStream(self._passby_config(), self.p["max_buffer_s"])
            self.analysers[st] = PassAnalyser(self._analysis_config())
        self.channels[st] = block.channels
        for cp in self.streams[st].feed(block, reference=rails[0]):
            self._analyse(st, cp)

    def _speed(self) -> tuple[float | None, str]:
        src = self.p["speed_source"]
        if src == "parameter" and self.p["speed_m_s"] > 0:
            return self.p["speed_m_s"], "parameter"
        if src == "topic" and math.isfinite(self.topic_speed) and self.topic_speed > 0:
            return self.topic_speed, "topic"
        return None, "axle_spacing"

    def _analyse(self, station: str, cp) -> None:
        speed, source = self._speed()
        res = self.analysers[station].analyse(cp, self.channels[station], self.resonances,
                                              speed, source)
        self.passes += 1
        src_const = {"axle_spacing": PassBy.SPEED_SOURCE_AXLE_SPACING,
                     "topic": PassBy.SPEED_SOURCE_TOPIC,
                     "parameter": PassBy.SPEED_SOURCE_PARAMETER}[res.speed_source]
        ref = next(c.id for c in self.channels[station] if c.location.is_rail)
        self.pub_pass.publish(PassBy(
            header=header(cp.end_ns), station_id=station, pass_id=cp.pass_id,
            start=ns_to_time(cp.start_ns), end=ns_to_time(cp.end_ns),
            axle_times=[ns_to_time(t) for t in cp.axle_times_ns], speed_m_s=float(res.speed_m_s),
            speed_std_m_s=float(cp.speed_std_m_s) if source == "axle_spacing" else math.nan,
            speed_source=src_const, bogie_wheelbase_m=self.p["bogie_wheelbase_m"],
            channel_id=ref))
        for ch in res.channels:
            self.pub_report.publish(self._report(station, cp, res, ch))
        for rail, sup, f, h1, coh, k in res.transmissibility:
            cfg = WelchConfig(sample_rate_hz=cp.sample_rate_hz, segment_length=2 * (len(f) - 1))
            self.pub_tr.publish(spectrum_to_msg(cp.end_ns, station, rail, h1, cfg, k,
                                                Spectrum.QUANTITY_TRANSMISSIBILITY, sup, "1"))
            self.pub_tr.publish(spectrum_to_msg(cp.end_ns, station, rail, coh, cfg, k,
                                                Spectrum.QUANTITY_COHERENCE, sup, "1"))
        for alert, active in res.observations:
            msg = alert_to_msg(alert, station)
            msg.severity = alert.severity if active else 0
            self.pub_obs.publish(msg)

    def _report(self, station, cp, res, ch) -> CorrugationReport:
        a, risk, fx = ch.analysis, ch.risk, ch.fixing
        mech = {"fixed_frequency": CorrugationReport.MECHANISM_FIXED_FREQUENCY,
                "fixed_wavelength": CorrugationReport.MECHANISM_FIXED_WAVELENGTH}.get(
                    fx.mechanism, CorrugationReport.MECHANISM_UNKNOWN)
        msg = CorrugationReport(header=header(cp.end_ns), station_id=station, channel_id=ch.channel,
                                pass_id=cp.pass_id, speed_m_s=float(res.speed_m_s),
                                mechanism=mech, mechanism_confidence=float(fx.confidence),
                                risk=float(risk.value), risk_terms=list(risk.terms),
                                verdict=verdict(res, ch))
        msg.peaks = [SpectralPeak(frequency_hz=p.frequency_hz, width_hz=p.width_hz,
                                  level_db=p.level_db, snr_db=p.snr_db,
                                  wavelength_m=p.wavelength_m, polygon_order=p.polygon_order,
                                  nearest_resonance=p.nearest_resonance,
                                  nearest_resonance_hz=p.nearest_resonance_hz) for p in a.peaks]
        msg.wavelength_band_lower_m = float64_array(a.band_lower_m)
        msg.wavelength_band_upper_m = float64_array(a.band_upper_m)
        msg.wavelength_band_rms_m_s2 = float32_array(a.band_rms_m_s2)
        msg.risk_term_values = float32_array(list(risk.terms.values()))
        return msg
