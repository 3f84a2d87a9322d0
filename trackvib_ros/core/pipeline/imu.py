"""sensor_msgs/Imu samples batched into Blocks (one channel per Imu topic and axis).

The rate is 1e9 / median(stamp differences) (Hz); stamps that do not increase make the
batch unusable (InputError), as they would give no rate.
"""
from __future__ import annotations

import math
import re

import numpy as np

from ..blocks import Axis, Block, Channel, Location
from ..errors import InputError


def channel_id_for_topic(topic: str) -> str:
    """'/imu/data' -> 'imu_data'."""
    return re.sub(r"[^A-Za-z0-9_]+", "_", topic).strip("_") or "imu"


def imu_block(station: str, seq: int, stamps_ns, values, channel: Channel) -> Block:
    """One Block from Imu accelerations (m/s^2) at their stamps (ns)."""
    stamps = np.asarray(stamps_ns, dtype=np.int64)
    x = np.asarray(values, dtype=np.float32)
    dt = np.diff(stamps)
    if dt.size == 0 or np.median(dt) <= 0:
        raise InputError(f"{channel.id}: Imu stamps do not increase")
    return Block(station, seq, int(stamps[0]), 1e9 / float(np.median(dt)), (channel,), x[None, :])


def imu_channel(topic: str, location: str = "sleeper", axis: str = "z") -> Channel:
    return Channel(channel_id_for_topic(topic), Location[location.upper()],
                   Axis.VERTICAL if axis == "z" else Axis.LATERAL, 0.0, math.nan, 0.0)
