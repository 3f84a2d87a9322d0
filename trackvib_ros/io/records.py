"""Station records from bags: trackvib AccelerationBlocks and sensor_msgs/Imu topics.

``station_blocks`` streams (station, Block) in log-time order from one bag (memory: one
Imu batch per topic), and (station, speed m/s) for std_msgs/Float64 on ``<ns>/<station>/speed``
(a measured train speed, as the simulator writes). ``analyze_into`` feeds them to
core.station analyses (one per station). Imu topics become one channel each (``imu_samples`` per block), with
the id, location and axis of the channel map (YAML: ``{topic: {id, location, axis,
station}}``; default location unknown, axis z, station = the bag's name).
"""
from __future__ import annotations

from pathlib import Path
from typing import Iterator

from ..core.blocks import Block
from ..core.errors import ConfigError, InputError
from ..core.pipeline.imu import channel_id_for_topic, imu_block, imu_channel
from rosbags.serde import SerdeError

from .bags import BagError, read_messages
from .messages import BLOCK_TYPE, block_from_msg
from .typestore import typestore

IMU_TYPE = "sensor_msgs/msg/Imu"
SPEED_TYPE = "std_msgs/msg/Float64"
AXES = ("x", "y", "z")


def station_blocks(path: str | Path, topics: list[str] | None = None,
                   channel_map: dict | None = None, imu_samples: int = 256,
                   progress=None) -> Iterator[tuple[str, Block]]:
    """(station id, Block) from every block or Imu topic of the bag; progress(k) per message."""
    ts = typestore()
    cmap = channel_map or {}
    imu: dict[str, dict] = {}
    for k, (topic, msgtype, t, raw, _) in enumerate(read_messages(path, topics)):
        if progress:
            progress(k + 1)
        if msgtype == SPEED_TYPE and topic.endswith("/speed") and topic.count("/") >= 2:
            yield topic.split("/")[-2], float(ts.deserialize_cdr(raw, msgtype).data)
            continue
        if msgtype not in (BLOCK_TYPE, IMU_TYPE):
            continue
        try:
            m = ts.deserialize_cdr(raw, msgtype)
            b = block_from_msg(m) if msgtype == BLOCK_TYPE else None
        except (SerdeError, InputError, ValueError) as exc:
            raise BagError(f"{path}: message {k + 1} on {topic} (log time {t} ns) does not "
                           f"decode: {exc}") from None
        if b is not None:
            yield b.station_id, b
        else:
            st = imu.setdefault(topic, _imu_state(topic, cmap.get(topic, {}), Path(path).stem))
            st["stamps"].append(m.header.stamp.sec * 10**9 + m.header.stamp.nanosec)
            st["values"].append(getattr(m.linear_acceleration, st["axis"]))
            if len(st["values"]) >= imu_samples:
                yield from _flush(st)
    for st in imu.values():
        if len(st["values"]) > 1:
            yield from _flush(st)


def analyze_into(stations: dict, path, make, topics=None, channel_map=None,
                 progress=None) -> int:
    """Feed every block and speed of the bag to ``stations[station]`` (created by
    ``make(station)``, a core.station.StationAnalysis); returns the number of blocks."""
    n = 0
    for station, item in station_blocks(path, topics, channel_map, progress=progress):
        if station not in stations:
            stations[station] = make(station)
        if isinstance(item, float):
            stations[station].set_speed(item)
        else:
            stations[station].feed(item)
            n += 1
    return n


def _imu_state(topic: str, spec: dict, default_station: str) -> dict:
    bad = set(spec) - {"id", "location", "axis", "station"}
    if bad:
        raise ConfigError(f"channel map for {topic}: unknown key(s) {', '.join(sorted(bad))}")
    axis = spec.get("axis", "z")
    if axis not in AXES:
        raise ConfigError(f"channel map for {topic}: axis must be x, y or z")
    try:
        ch = imu_channel(topic, spec.get("location", "unknown"), axis)
    except KeyError:
        raise ConfigError(f"channel map for {topic}: unknown location "
                          f"{spec.get('location')!r}") from None
    if "id" in spec:
        ch = type(ch)(str(spec["id"]), ch.location, ch.axis, ch.position_m,
                      ch.offset_from_support_m, ch.full_scale_m_s2)
    return {"topic": topic, "axis": axis, "channel": ch, "stamps": [], "values": [],
            "seq": 0, "station": str(spec.get("station", default_station or
                                              channel_id_for_topic(topic)))}


def _flush(st: dict):
    stamps, values = st["stamps"], st["values"]
    st["stamps"], st["values"] = [], []
    try:
        block = imu_block(st["station"], st["seq"], stamps, values, st["channel"])
    except InputError:
        return
    # jitter of the median interval must not split the record: keep the first batch's
    # rate (rounded to 0.1 Hz) while later batches stay within 2 % of it
    nominal = st.setdefault("rate", round(block.sample_rate_hz, 1))
    if abs(block.sample_rate_hz / nominal - 1) < 0.02:
        block = Block(block.station_id, block.sequence, block.stamp_ns, nominal,
                      block.channels, block.samples)
    else:
        st["rate"] = round(block.sample_rate_hz, 1)
    st["seq"] += 1
    yield st["station"], block
