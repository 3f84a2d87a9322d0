"""Files and bags: the rosbags typestore from msg_defs, message <-> core data, MCAP.

No rclpy here, so offline tools run without a ROS build.
"""
