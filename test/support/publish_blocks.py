"""Child process for transport tests: publish N deterministic acceleration blocks.

Usage: python publish_blocks.py TOPIC N CHANNELS SAMPLES SEED [LINGER_S]
Waits for a subscriber, publishes reliably, then waits until the subscriber is gone, at
most LINGER_S (default 30) seconds.
"""
import sys
import time

import numpy as np
import rclpy
from rclpy.qos import QoSProfile, ReliabilityPolicy

from trackvib_ros.core.blocks import Block, Channel, Location
from trackvib_ros.ros.conversions import block_to_msg
from trackvib_msgs.msg import AccelerationBlock


def make_blocks(n_blocks, n_ch, n, seed, fs=25600.0):
    rng = np.random.default_rng(seed)
    chans = tuple(Channel(f"ch{i}", Location.RAIL_FOOT if i % 2 == 0 else Location.SLEEPER)
                  for i in range(n_ch))
    t0 = 1_700_000_000_000_000_000
    return [Block("test_station", k, t0 + round(k * n * 1e9 / fs), fs, chans,
                  rng.standard_normal((n_ch, n)).astype(np.float32)) for k in range(n_blocks)]


def main():
    topic, n_blocks, n_ch, n, seed = sys.argv[1], *map(int, sys.argv[2:6])
    linger_s = float(sys.argv[6]) if len(sys.argv) > 6 else 30.0
    rclpy.init()
    node = rclpy.create_node("block_publisher")
    try:
        qos = QoSProfile(depth=max(64, n_blocks), reliability=ReliabilityPolicy.RELIABLE)
        pub = node.create_publisher(AccelerationBlock, topic, qos)
        deadline = time.monotonic() + 30
        while pub.get_subscription_count() == 0 and time.monotonic() < deadline:
            time.sleep(0.05)
        for block in make_blocks(n_blocks, n_ch, n, seed):
            pub.publish(block_to_msg(block))
            time.sleep(0.002)
        deadline = time.monotonic() + linger_s
        while pub.get_subscription_count() > 0 and time.monotonic() < deadline:
            time.sleep(0.05)
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    main()
