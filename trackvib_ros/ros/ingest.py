"""ingest: validates acceleration blocks (and batches sensor_msgs/Imu streams into blocks),
republishes clean blocks, and reports sensor faults as observations.

Subscribes ``accel`` (trackvib_msgs/AccelerationBlock) and each of ``imu_topics``
(sensor_msgs/Imu); publishes ``blocks`` (channels with a meaningless signal removed) and
``observations`` (trackvib_msgs/Alert, kind sensor_fault; severity 0 = condition absent).
"""
from __future__ import annotations


from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from sensor_msgs.msg import Imu
from std_msgs.msg import Header
from trackvib_msgs.msg import AccelerationBlock, Alert as AlertMsg

from ..core.pipeline.alerts import SEVERITY_OK, SEVERITY_WARNING, Alert
from ..core.blocks import Block, Location
from ..core.errors import InputError
from ..core.pipeline.faults import FaultConfig, FaultMonitor
from ..core.pipeline.imu import imu_block, imu_channel
from ..io.messages import stamp_to_ns
from .conversions import alert_to_msg, block_from_msg, block_to_msg
from .params import ParamNode, ParamSpec
from .qos import events_qos, stream_qos

CLEAR_OBSERVATIONS = 10   # inactive observations sent after a fault was last seen


def _location_check(v):
    return None if v.upper() in Location.__members__ else \
        f"unknown location; one of {[m.lower() for m in Location.__members__]}"


SPECS = [
    ParamSpec("station_id", "station", "Station id used when a block carries none, and in "
              "observations.", read_only=True),
    ParamSpec("expected_rate_hz", 0.0, "Sample rate every block must have, Hz (0 = accept "
              "any, but a change mid-stream is still a fault).", 0.0, 1e6),
    ParamSpec("stamp_tolerance_s", 0.002, "Largest stamp error against the continuation of "
              "the previous block before a stamp_jump, s.", 1e-6, 10.0),
    ParamSpec("flat_std_m_s2", 1e-6, "A channel whose standard deviation is below this is "
              "flat, m/s^2.", 0.0, 10.0),
    ParamSpec("dead_after_s", 10.0, "Flat for this long makes a channel dead, s.", 0.1, 3600.0),
    ParamSpec("queue_depth", 200, "History depth of the block subscription (read-only: sizes "
              "buffers); keep it above rate x 0.1 s.", 10, 100000, read_only=True),
    ParamSpec("reliable", False, "Reliable instead of best-effort stream QoS.", read_only=True),
    ParamSpec("imu_topics", [""], "sensor_msgs/Imu topics to batch into blocks (empty: none).",
              read_only=True),
    ParamSpec("imu_block_samples", 200, "Imu samples per block.", 8, 100000, read_only=True),
    ParamSpec("imu_axis", "z", "Imu linear_acceleration axis taken as the channel.",
              choices=("x", "y", "z"), read_only=True),
    ParamSpec("imu_location", "sleeper", "Location of the Imu channels.", check=_location_check,
              read_only=True),
    ParamSpec("diagnostics_period_s", 1.0, "Interval of the ingest counters on /diagnostics "
              "(node clock), s.", 0.05, 3600.0, read_only=True),
]


class IngestNode(ParamNode):
    def __init__(self, **kwargs):
        super().__init__("ingest", **kwargs)
        self.declare_specs(SPECS)
        self.monitors: dict[str, FaultMonitor] = {}
        self.recent: dict[tuple, int] = {}
        self.rejected_malformed = 0
        self.blocks_out = 0
        qos = stream_qos(self.p["queue_depth"], self.p["reliable"])
        self.pub_blocks = self.create_publisher(AccelerationBlock, "blocks", qos)
        self.pub_obs = self.create_publisher(AlertMsg, "observations", events_qos())
        self.create_subscription(AccelerationBlock, "accel", self.on_block, qos)
        self.blocks_in = 0
        self.pub_diag = self.create_publisher(DiagnosticArray, "/diagnostics", 10)
        self.create_timer(self.p["diagnostics_period_s"], self.publish_diagnostics)
        self.imu = {}
        for topic in [t for t in self.p["imu_topics"] if t]:
            self.imu[topic] = {"samples": [], "stamps": [], "seq": 0}
            self.create_subscription(Imu, topic, lambda m, t=topic: self.on_imu(t, m), qos)

    def on_params_changed(self, names):
        for m in self.monitors.values():
            m.config = self._fault_config()

    def _fault_config(self) -> FaultConfig:
        return FaultConfig(expected_rate_hz=self.p["expected_rate_hz"] or None,
                           stamp_tolerance_s=self.p["stamp_tolerance_s"],
                           flat_std_m_s2=self.p["flat_std_m_s2"],
                           dead_after_s=self.p["dead_after_s"])

    # --- native blocks ---------------------------------------------------------------
    def publish_diagnostics(self) -> None:
        """Counters of what ingest took and rejected: one status per station."""
        status = []
        for station, mon in sorted(self.monitors.items()):
            st = DiagnosticStatus(name=f"trackvib/{station}/ingest", hardware_id=station,
                                  level=DiagnosticStatus.OK, message="counters")
            st.values = [KeyValue(key="blocks_in", value=str(self.blocks_in)),
                         KeyValue(key="blocks_out", value=str(self.blocks_out)),
                         KeyValue(key="rejected_malformed", value=str(self.rejected_malformed))]
            st.values += [KeyValue(key=k, value=str(v)) for k, v in mon.counts.items()]
            status.append(st)
        if status:
            self.pub_diag.publish(DiagnosticArray(
                header=Header(stamp=self.get_clock().now().to_msg()), status=status))

    def on_block(self, msg: AccelerationBlock) -> None:
        self.blocks_in += 1
        try:
            block = block_from_msg(msg)
        except InputError as exc:
            self.rejected_malformed += 1
            self._observe(Alert("sensor_fault", SEVERITY_WARNING, msg.station_id or
                                self.p["station_id"], stamp_to_ns(msg.header.stamp),
                                f"malformed block: {exc}", topic="malformed"), True)
            return
        self.process(block)

    def process(self, block: Block) -> None:
        station = block.station_id or self.p["station_id"]
        if station not in self.monitors:
            cfg = self._fault_config()
            if not cfg.expected_rate_hz:
                cfg = FaultConfig(**{**cfg.__dict__, "expected_rate_hz": block.sample_rate_hz})
            self.monitors[station] = FaultMonitor(cfg)
        verdict = self.monitors[station].check(block)
        seen = set()
        for f in verdict.faults:
            key = (f.kind, f.source)
            seen.add(key)
            self.recent[key] = CLEAR_OBSERVATIONS
            self._observe(Alert("sensor_fault", SEVERITY_WARNING, f.source, block.stamp_ns,
                                f"{f.kind}: {f.reason}", topic=f.kind, value=f.value,
                                threshold=f.threshold), True)
        for key in [k for k in self.recent if k not in seen]:
            self.recent[key] -= 1
            self._observe(Alert("sensor_fault", SEVERITY_OK, key[1], block.stamp_ns,
                                f"{key[0]} no longer seen", topic=key[0]), False)
            if self.recent[key] <= 0:
                del self.recent[key]
        if verdict.reject_block:
            return
        keep = [i for i, ch in enumerate(block.channels) if ch.id not in verdict.bad_channels]
        if not keep:
            return
        if len(keep) < len(block.channels):
            block = Block(block.station_id, block.sequence, block.stamp_ns,
                          block.sample_rate_hz, tuple(block.channels[i] for i in keep),
                          block.samples[keep])
        self.pub_blocks.publish(block_to_msg(block))
        self.blocks_out += 1

    def _observe(self, alert: Alert, active: bool) -> None:
        msg = alert_to_msg(alert, self.p["station_id"])
        msg.severity = alert.severity if active else SEVERITY_OK
        self.pub_obs.publish(msg)

    # --- sensor_msgs/Imu batching -------------------------------------------------------
    def on_imu(self, topic: str, msg: Imu) -> None:
        st = self.imu[topic]
        a = getattr(msg.linear_acceleration, self.p["imu_axis"])
        st["samples"].append(a)
        st["stamps"].append(stamp_to_ns(msg.header.stamp))
        if len(st["samples"]) >= self.p["imu_block_samples"]:
            self._flush_imu(topic, st)

    def _flush_imu(self, topic: str, st: dict) -> None:
        stamps, values = st["stamps"], st["samples"]
        st["samples"], st["stamps"] = [], []
        try:
            block = imu_block(self.p["station_id"], st["seq"], stamps, values,
                              imu_channel(topic, self.p["imu_location"], self.p["imu_axis"]))
        except InputError:
            self._observe(Alert("sensor_fault", SEVERITY_WARNING, topic, int(stamps[-1]),
                                "Imu stamps do not increase", topic="timing_jitter"), True)
            return
        st["seq"] += 1
        self.process(block)
