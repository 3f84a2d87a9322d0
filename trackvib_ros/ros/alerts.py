"""alerts: aggregates observations into rate-limited alerts and publishes /diagnostics.

Subscribes ``observations`` and ``model_state``; publishes ``alerts`` (reliable, transient
local, depth ``history``) and, every ``diagnostics_period_s`` (node clock, so sim time
when use_sim_time is set), a DiagnosticArray: one status per sensor (its active faults),
per corrugation/resonance/pad condition, and the model's fit quality.
"""
from __future__ import annotations

import math

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from std_msgs.msg import Header
from trackvib_msgs.msg import Alert as AlertMsg, TrackModelState

from ..core.pipeline.alerts import AlertManager, AlertPolicy
from .conversions import alert_from_msg, alert_to_msg
from .params import ParamNode, ParamSpec
from .qos import events_qos, latched_qos

LEVEL = {0: DiagnosticStatus.OK, 1: DiagnosticStatus.OK, 2: DiagnosticStatus.WARN,
         3: DiagnosticStatus.ERROR}

SPECS = [
    ParamSpec("raise_after", 1, "Consecutive active observations before an alert.", 1, 1000),
    ParamSpec("clear_after", 3, "Consecutive inactive observations before it clears.", 1, 1000),
    ParamSpec("repeat_s", 60.0, "Re-announce a steady alert at most this often, s.", 0.0, 86400.0),
    ParamSpec("history", 100, "Alerts kept for late joiners (read-only).", 1, 10000,
              read_only=True),
    ParamSpec("diagnostics_period_s", 1.0, "Interval of /diagnostics, s.", 0.05, 3600.0,
              read_only=True),
    ParamSpec("station_id", "station", "Station named in the diagnostics.", read_only=True),
]


class AlertsNode(ParamNode):
    def __init__(self, on_alert=None, **kwargs):
        super().__init__("alerts", **kwargs)
        self.declare_specs(SPECS)
        self.manager = AlertManager(self._policy())
        self.on_alert = on_alert
        self.pub = self.create_publisher(AlertMsg, "alerts", latched_qos(self.p["history"]))
        self.pub_diag = self.create_publisher(DiagnosticArray, "/diagnostics", 10)
        self.create_subscription(AlertMsg, "observations", self.on_observation, events_qos(1000))
        self.create_subscription(TrackModelState, "model_state", self.on_model, latched_qos())
        self.create_timer(self.p["diagnostics_period_s"], self.publish_diagnostics)
        self.last: dict = {}
        self.sent: list = []
        self.fit_quality = math.nan
        self.passes_fitted = 0

    def _policy(self) -> AlertPolicy:
        return AlertPolicy(raise_after=self.p["raise_after"], clear_after=self.p["clear_after"],
                           repeat_s=self.p["repeat_s"])

    def on_params_changed(self, names):
        self.manager.policy = self._policy()

    def on_model(self, msg: TrackModelState) -> None:
        self.fit_quality, self.passes_fitted = msg.fit_quality, msg.passes_fitted

    def on_observation(self, msg: AlertMsg) -> None:
        obs = alert_from_msg(msg)
        active = msg.severity > 0
        self.last[obs.key] = (obs, active)
        for alert in self.manager.observe(obs, active):
            out = alert_to_msg(alert, msg.station_id)
            self.pub.publish(out)
            self.sent.append(alert)
            if self.on_alert:
                self.on_alert(alert, msg.station_id)

    def publish_diagnostics(self) -> None:
        raised = set(self.manager.active())
        sensors: dict[str, list] = {}
        status = []
        for key, (obs, active) in sorted(self.last.items()):
            kind, source, topic = key
            if kind == "sensor_fault":
                sensors.setdefault(source, [])
                if key in raised:
                    sensors[source].append(obs)
                continue
            st = DiagnosticStatus(name=f"trackvib/{self.p['station_id']}/{kind}/{source}",
                                  hardware_id=source,
                                  level=LEVEL[obs.severity] if key in raised else DiagnosticStatus.OK,
                                  message=obs.reason[:200])
            st.values = [KeyValue(key="value", value=f"{obs.value:.4g} {obs.unit}")]
            status.append(st)
        for source, faults in sorted(sensors.items()):
            st = DiagnosticStatus(name=f"trackvib/{self.p['station_id']}/sensor/{source}",
                                  hardware_id=source)
            if faults:
                st.level = DiagnosticStatus.WARN
                st.message = "; ".join(sorted({f.reason.split(':')[0] for f in faults}))
            else:
                st.level, st.message = DiagnosticStatus.OK, "ok"
            status.append(st)
        model = DiagnosticStatus(name=f"trackvib/{self.p['station_id']}/model_fit",
                                 hardware_id="twin", level=DiagnosticStatus.OK,
                                 message=f"fit quality R^2 {self.fit_quality:.3f} after "
                                         f"{self.passes_fitted} passes"
                                 if math.isfinite(self.fit_quality) else "no fit yet")
        if math.isfinite(self.fit_quality) and self.fit_quality < 0.8:
            model.level = DiagnosticStatus.WARN
        status.append(model)
        self.pub_diag.publish(DiagnosticArray(
            header=Header(stamp=self.get_clock().now().to_msg()), status=status))

