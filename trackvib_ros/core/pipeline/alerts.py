"""Alert aggregation: hysteresis, rate limiting and escalation, so a steady condition does
not flood and a cleared one says so once.

Every observation names a condition (kind, source, topic) and whether it is active, with
its severity and the values that triggered it. A condition raises after ``raise_after``
consecutive active observations, re-announces at most every ``repeat_s`` seconds (message
time) unless its severity rises, and clears (one SEVERITY_OK alert) after ``clear_after``
consecutive inactive ones.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

SEVERITY_OK, SEVERITY_INFO, SEVERITY_WARNING, SEVERITY_ALARM = 0, 1, 2, 3
KINDS = ("resonance", "corrugation_risk", "pad_drift", "sensor_fault")


@dataclass(frozen=True)
class Alert:
    """An alert with the quantities that triggered it (NaN where not applicable)."""

    kind: str
    severity: int
    source: str
    stamp_ns: int
    reason: str
    topic: str = ""                 # what distinguishes conditions of one kind and source
    pass_id: int = 0
    frequency_hz: float = math.nan
    wavelength_m: float = math.nan
    speed_m_s: float = math.nan
    value: float = math.nan
    threshold: float = math.nan
    unit: str = ""
    resonance: str = ""
    band: str = ""

    @property
    def key(self) -> tuple:
        return (self.kind, self.source, self.topic)


@dataclass(frozen=True, kw_only=True)
class AlertPolicy:
    raise_after: int = 1
    clear_after: int = 3
    repeat_s: float = 60.0


@dataclass
class _State:
    active_run: int = 0
    inactive_run: int = 0
    raised: bool = False
    severity: int = SEVERITY_OK
    last_sent_ns: int = -(10 ** 30)


@dataclass
class AlertManager:
    policy: AlertPolicy = field(default_factory=AlertPolicy)
    states: dict = field(default_factory=dict)
    suppressed: int = 0

    def observe(self, alert: Alert, active: bool) -> list[Alert]:
        """Feed one observation; returns the alerts to publish now (possibly none)."""
        st = self.states.setdefault(alert.key, _State())
        p = self.policy
        if active:
            st.active_run += 1
            st.inactive_run = 0
            if st.active_run < p.raise_after:
                return []
            due = (alert.stamp_ns - st.last_sent_ns) * 1e-9 >= p.repeat_s
            if not st.raised or alert.severity > st.severity or due:
                st.raised, st.severity, st.last_sent_ns = True, alert.severity, alert.stamp_ns
                return [alert]
            self.suppressed += 1
            return []
        st.active_run = 0
        st.inactive_run += 1
        if st.raised and st.inactive_run >= p.clear_after:
            st.raised, st.severity, st.last_sent_ns = False, SEVERITY_OK, alert.stamp_ns
            return [replace(alert, severity=SEVERITY_OK,
                            reason=f"cleared: {alert.reason}" if alert.reason else "cleared")]
        return []

    def active(self) -> list[tuple]:
        return [k for k, s in self.states.items() if s.raised]
