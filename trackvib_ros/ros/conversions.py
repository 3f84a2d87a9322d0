"""core.blocks.Block -> rclpy trackvib_msgs messages (decoding is io.messages.block_from_msg).

``float32[]`` fields are filled with ``array.array('f', bytes)``: one buffer copy, about
200 times cheaper than assigning a numpy array (which rclpy copies element by element).
"""
from __future__ import annotations

import array

import numpy as np
from builtin_interfaces.msg import Time
from std_msgs.msg import Header
from trackvib_msgs.msg import AccelerationBlock, ChannelInfo

from ..core.blocks import Block
from ..io.messages import block_fields, block_from_msg, channel_fields, ns_to_sec_nanosec

__all__ = ["block_from_msg", "block_to_msg", "float32_array", "ns_to_time", "header"]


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
