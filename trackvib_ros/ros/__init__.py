"""rclpy nodes and message conversion: the only layer that imports rclpy."""
