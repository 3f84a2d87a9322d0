"""Shared body of the test publisher processes: wait for a subscriber, publish, linger."""
import time

import rclpy
from rclpy.qos import QoSProfile, ReliabilityPolicy


def publish_all(node_name: str, msg_type, topic: str, messages, depth: int = 1000,
                pause=lambda k: None, linger_s: float = 2.0) -> None:
    """Publish ``messages`` (an iterable) reliably once a subscriber is there."""
    rclpy.init()
    node = rclpy.create_node(node_name)
    try:
        pub = node.create_publisher(msg_type, topic,
                                    QoSProfile(depth=depth, reliability=ReliabilityPolicy.RELIABLE))
        deadline = time.monotonic() + 30
        while pub.get_subscription_count() == 0 and time.monotonic() < deadline:
            time.sleep(0.05)
        time.sleep(0.5)
        for k, msg in enumerate(messages):
            pub.publish(msg)
            pause(k)
        # reliable delivery holds only while the writer exists: wait for every ack first
        # (a loaded host lagged by more than the linger time and lost the tail)
        from rclpy.duration import Duration
        pub.wait_for_all_acked(Duration(seconds=30.0))
        time.sleep(linger_s)
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
