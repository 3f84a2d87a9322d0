"""Core data <-> rclpy trackvib_msgs messages (block decoding is io.messages.block_from_msg).

``float32[]`` fields are filled with ``array.array('f', bytes)``: one buffer copy, about
200 times cheaper than assigning a numpy array (which rclpy copies element by element).
"""
from __future__ import annotations

import array

import numpy as np
from builtin_interfaces.msg import Time
from std_msgs.msg import Header
from trackvib_msgs.msg import AccelerationBlock, Alert as AlertMsg, BandLevels, ChannelInfo, \
    Spectrum

from ..core.pipeline.alerts import Alert
from ..core.blocks import Block
from ..core.signal.levels import A0_M_S2, REFERENCE_UNIT
from ..io.messages import (block_fields, block_from_msg, channel_fields, ns_to_sec_nanosec,
                           stamp_to_ns)

__all__ = ["block_from_msg", "block_to_msg", "float32_array", "float64_array", "ns_to_time",
           "header", "alert_to_msg", "alert_from_msg", "spectrum_to_msg", "band_levels_to_msg"]


def float32_array(values: np.ndarray) -> array.array:
    """A ``float32[]`` field value from any numeric numpy array, by one buffer copy."""
    return array.array("f", np.ascontiguousarray(values, dtype=np.float32).tobytes())


def float64_array(values: np.ndarray) -> array.array:
    """A ``float64[]`` field value from any numeric numpy array, by one buffer copy."""
    return array.array("d", np.ascontiguousarray(values, dtype=np.float64).tobytes())


def ns_to_time(ns: int) -> Time:
    sec, nanosec = ns_to_sec_nanosec(ns)
    return Time(sec=sec, nanosec=nanosec)


def header(stamp_ns: int, frame_id: str = "") -> Header:
    return Header(stamp=ns_to_time(stamp_ns), frame_id=frame_id)


def block_to_msg(block: Block, frame_id: str = "") -> AccelerationBlock:
    """An rclpy AccelerationBlock holding ``block`` (samples channel-major, float32)."""
    msg = AccelerationBlock(header=header(block.stamp_ns, frame_id), **block_fields(block))
    msg.channels = [ChannelInfo(**channel_fields(c)) for c in block.channels]
    msg.samples_m_s2 = float32_array(block.samples)
    return msg


# --- analysis results -> messages ------------------------------------------------------
def alert_to_msg(alert, station_id: str):
    return AlertMsg(header=header(alert.stamp_ns), station_id=station_id, kind=alert.kind,
                    severity=int(alert.severity), source=alert.source, condition=alert.topic,
                    pass_id=int(alert.pass_id),
                    frequency_hz=float(alert.frequency_hz), wavelength_m=float(alert.wavelength_m),
                    speed_m_s=float(alert.speed_m_s), value=float(alert.value),
                    threshold=float(alert.threshold), unit=alert.unit, resonance=alert.resonance,
                    band=alert.band, reason=alert.reason)


def alert_from_msg(msg):
    return Alert(kind=msg.kind, severity=int(msg.severity), source=msg.source,
                 stamp_ns=stamp_to_ns(msg.header.stamp), reason=msg.reason,
                 topic=msg.condition, pass_id=int(msg.pass_id),
                 frequency_hz=msg.frequency_hz, wavelength_m=msg.wavelength_m,
                 speed_m_s=msg.speed_m_s, value=msg.value, threshold=msg.threshold,
                 unit=msg.unit, resonance=msg.resonance, band=msg.band)


def spectrum_to_msg(stamp_ns: int, station_id: str, channel_id: str, values, config,
                    averages: float, quantity: int, response_channel_id: str = "",
                    unit: str | None = None):
    v = np.asarray(values)
    msg = Spectrum(header=header(stamp_ns), station_id=station_id, channel_id=channel_id,
                   response_channel_id=response_channel_id, quantity=quantity,
                   start_frequency_hz=0.0, resolution_hz=float(config.resolution_hz),
                   sample_rate_hz=float(config.sample_rate_hz), window=config.window,
                   segment_length=int(config.segment_length),
                   overlap=int(config.overlap_samples), detrend=config.detrend,
                   averaging=Spectrum.AVERAGING_LINEAR if config.averaging == "linear"
                   else Spectrum.AVERAGING_EXPONENTIAL,
                   averages=float(averages), unit=unit if unit is not None else config.unit)
    msg.values = float32_array(v.real)
    if np.iscomplexobj(v):
        msg.values_imag = float32_array(v.imag)
    return msg


def band_levels_to_msg(stamp_ns: int, station_id: str, channel_id: str, bands, levels_db,
                       method: int, integration_time_s: float, overall_db: float,
                       weighting: str = "Z"):
    msg = BandLevels(header=header(stamp_ns), station_id=station_id, channel_id=channel_id,
                     bands_per_octave=int(bands.bands_per_octave), method=method,
                     reference_value=A0_M_S2, reference_unit=REFERENCE_UNIT,
                     weighting=weighting, integration_time_s=float(integration_time_s),
                     overall_level_db=float(overall_db))
    msg.mid_frequencies_hz = float64_array(bands.mid_hz)
    msg.levels_db = float32_array(levels_db)
    return msg
