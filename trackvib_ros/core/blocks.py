"""Multi-channel acceleration blocks as plain numpy data (no message types here).

Samples are m/s^2, shape (channels, samples_per_channel), float32 as the wire format.
"""
from __future__ import annotations

import enum
import math
from dataclasses import dataclass, field

import numpy as np

from .errors import InputError

#: The highest sample rate a block may declare (no accelerometer DAQ samples faster; a
#: larger value is a corrupt message, not a signal).
MAX_SAMPLE_RATE_HZ = 10e6


class Location(enum.IntEnum):
    """Mounting location; values equal trackvib_msgs/ChannelInfo LOCATION_* constants."""

    UNKNOWN = 0
    RAIL_HEAD = 1
    RAIL_FOOT = 2
    RAIL_WEB = 3
    SLEEPER = 4
    SLAB = 5
    LADDER_BEAM = 6
    RAIL_DAMPER = 7
    GROUND = 8

    @property
    def is_rail(self) -> bool:
        return self in (Location.RAIL_HEAD, Location.RAIL_FOOT, Location.RAIL_WEB)

    @property
    def is_support(self) -> bool:
        return self in (Location.SLEEPER, Location.SLAB, Location.LADDER_BEAM)


class Axis(enum.IntEnum):
    """Measuring axis; values equal trackvib_msgs/ChannelInfo AXIS_* constants."""

    UNKNOWN = 0
    VERTICAL = 1
    LATERAL = 2
    LONGITUDINAL = 3


def _nan_free(values: tuple) -> tuple:
    """Replace float NaNs by None so that equal records compare equal."""
    return tuple(None if isinstance(v, float) and math.isnan(v) else v for v in values)


@dataclass(frozen=True, eq=False)
class Channel:
    """One accelerometer channel: id, location, axis, chainage (m), offset from support (m),
    measuring range (m/s^2 peak, 0 = unknown)."""

    id: str
    location: Location = Location.UNKNOWN
    axis: Axis = Axis.VERTICAL
    position_m: float = 0.0
    offset_from_support_m: float = math.nan
    full_scale_m_s2: float = 0.0

    def _key(self) -> tuple:
        return _nan_free((self.id, self.location, self.axis, self.position_m,
                          self.offset_from_support_m, self.full_scale_m_s2))

    def __eq__(self, other: object) -> bool:
        return self._key() == other._key() if isinstance(other, Channel) else NotImplemented

    def __hash__(self) -> int:
        return hash(self._key())


@dataclass(frozen=True, eq=False)
class Block:
    """Synchronised samples of one DAQ unit.

    ``stamp_ns`` is the time of the first sample (ns since the epoch of the message clock),
    ``samples`` the accelerations in m/s^2 with shape (len(channels), n).
    """

    station_id: str
    sequence: int
    stamp_ns: int
    sample_rate_hz: float
    channels: tuple[Channel, ...]
    samples: np.ndarray = field(repr=False)

    def __post_init__(self) -> None:
        if self.samples.ndim != 2 or self.samples.shape[0] != len(self.channels):
            raise InputError(
                f"samples must have shape (channels={len(self.channels)}, n), "
                f"got {self.samples.shape}")
        if not (math.isfinite(self.sample_rate_hz) and
                0 < self.sample_rate_hz <= MAX_SAMPLE_RATE_HZ):
            raise InputError(f"sample_rate_hz must be in (0, {MAX_SAMPLE_RATE_HZ:g}] Hz, got "
                             f"{self.sample_rate_hz:g}")

    @property
    def samples_per_channel(self) -> int:
        return int(self.samples.shape[1])

    @property
    def duration_s(self) -> float:
        return self.samples_per_channel / self.sample_rate_hz

    @property
    def end_stamp_ns(self) -> int:
        """Time of the sample after the last one, ns: the expected stamp of the next block."""
        return self.stamp_ns + round(self.samples_per_channel * 1e9 / self.sample_rate_hz)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Block):
            return NotImplemented
        return (self.station_id, self.sequence, self.stamp_ns, self.sample_rate_hz,
                self.channels) == (other.station_id, other.sequence, other.stamp_ns,
                                   other.sample_rate_hz, other.channels) and \
            np.array_equal(self.samples, other.samples, equal_nan=True)
