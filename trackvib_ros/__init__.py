"""trackvib: railway track vibration monitoring and track digital twin on ROS 2 Jazzy.

Layers import downward only: ``core`` (numpy/scipy) <- ``io`` (files, MCAP, typestore)
<- ``ros`` (rclpy nodes and message conversion) <- ``cli``.
"""

__version__ = "0.1.0"
