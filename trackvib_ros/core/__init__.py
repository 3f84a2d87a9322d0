"""Pure numerical core: signal processing, track model, analytics. No ROS imports."""
