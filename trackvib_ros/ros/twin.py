"""twin: holds the track model, publishes its state and resonance table, refits each pass.

Parameters ``track`` (preset name or YAML file) and ``overrides`` (section.field=value)
may change at run time; an invalid track is refused naming the parameter and the old model
stays. Subscribes ``pass_transmissibility``; publishes ``model_state`` (reliable,
transient local) and ``observations`` (pad_drift).
"""
from __future__ import annotations

import math

import numpy as np
from trackvib_msgs.msg import Alert as AlertMsg, Resonance, Spectrum, TrackModelState

from ..core.errors import TrackvibError
from ..core.pipeline.twin import Twin
from ..io.messages import float32_view, stamp_to_ns
from ..io.tracks import load_track
from .conversions import alert_to_msg, float64_array, header
from .params import ParamNode, ParamSpec
from .qos import events_qos, latched_qos


def _track_ok(value):
    try:
        load_track(value)
    except (TrackvibError, OSError) as exc:
        return str(exc)
    return None


SPECS = [
    ParamSpec("track", "metro-tangent-dtvi", "Track preset name or path of a YAML track "
              "description.", check=_track_ok),
    ParamSpec("overrides", [""], "Field overrides section.field=value applied to the track."),
    ParamSpec("fmax_hz", 1500.0, "Highest frequency of the periodic analysis, Hz.", 100.0, 5000.0),
    ParamSpec("refit", True, "Refit pad and foundation parameters from each pass."),
    ParamSpec("drift_baseline_fits", 10, "Fits that form the pad-stiffness baseline.", 2, 10000),
    ParamSpec("drift_alarm_sigma", 5.0, "CUSUM alarm level, in baseline standard deviations.",
              1.0, 50.0),
    ParamSpec("station_id", "station", "Station of the published model state.", read_only=True),
]


class TwinNode(ParamNode):
    def __init__(self, **kwargs):
        super().__init__("twin", **kwargs)
        self.declare_specs(SPECS)
        self.twin = Twin(self._load(), self.p["fmax_hz"], self.p["drift_baseline_fits"],
                         self.p["drift_alarm_sigma"])
        self.pub_state = self.create_publisher(TrackModelState, "model_state", latched_qos())
        self.pub_obs = self.create_publisher(AlertMsg, "observations", events_qos())
        self.create_subscription(Spectrum, "pass_transmissibility", self.on_spectrum,
                                 events_qos())
        self._pending: dict = {}
        self.refit_errors = 0
        self.publish_state(self.get_clock().now().nanoseconds)

    def _load(self, track=None, overrides=None):
        ov = [o for o in (overrides if overrides is not None else self.p["overrides"]) if o]
        return load_track(track or self.p["track"], ov)

    def check_update(self, name, value):
        if name in ("track", "overrides"):
            try:
                self._load(value if name == "track" else None,
                           value if name == "overrides" else None)
            except (TrackvibError, OSError) as exc:
                return str(exc)
        return None

    def on_params_changed(self, names):
        if names & {"track", "overrides", "fmax_hz"}:
            self.twin.fmax_hz = self.p["fmax_hz"]
            self.twin.set_track(self._load())
            self.publish_state(self.get_clock().now().nanoseconds)

    def on_spectrum(self, msg: Spectrum) -> None:
        key = (msg.station_id, msg.channel_id, msg.response_channel_id, stamp_to_ns(msg.header.stamp))
        self._pending.setdefault(key, {})[msg.quantity] = msg
        got = self._pending[key]
        if Spectrum.QUANTITY_TRANSMISSIBILITY in got and Spectrum.QUANTITY_COHERENCE in got:
            del self._pending[key]
            self._refit(key, got[Spectrum.QUANTITY_TRANSMISSIBILITY],
                        got[Spectrum.QUANTITY_COHERENCE])
        while len(self._pending) > 32:
            self._pending.pop(next(iter(self._pending)))

    def _refit(self, key, tr: Spectrum, coh: Spectrum) -> None:
        if not (self.p["refit"] and self.twin.can_refit):
            return
        f = tr.start_frequency_hz + tr.resolution_hz * np.arange(len(tr.values))
        h1 = float32_view(tr.values) + 1j * float32_view(tr.values_imag)
        try:
            obs = self.twin.refit(f, h1, float32_view(coh.values), key[3],
                                  f"{key[1]}->{key[2]}")
        except TrackvibError as exc:
            self.refit_errors += 1
            self.get_logger().warning(f"refit skipped: {exc}", throttle_duration_sec=10.0)
            return
        for alert, active in obs:
            m = alert_to_msg(alert, key[0])
            m.severity = alert.severity if active else 0
            self.pub_obs.publish(m)
        self.publish_state(key[3])

    def publish_state(self, stamp_ns: int) -> None:
        t = self.twin
        params = t.parameters()
        msg = TrackModelState(header=header(stamp_ns), station_id=self.p["station_id"],
                              model_source=self.p["track"], parameter_names=[p[0] for p in params],
                              parameter_units=[p[3] for p in params],
                              fit_quality=float(t.last_fit.r_squared) if t.last_fit else math.nan,
                              passes_fitted=t.fits)
        msg.parameter_values = float64_array([p[1] for p in params])
        msg.parameter_std = float64_array([p[2] for p in params])
        msg.resonances = [Resonance(name=r.name, frequency_hz=r.frequency_hz, meaning=r.meaning)
                          for r in t.table]
        msg.bounding_frequencies_hz = float64_array(t.periodic.bounding_frequencies_hz)
        self.pub_state.publish(msg)
