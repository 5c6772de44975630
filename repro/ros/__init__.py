"""The planner as a ROS 2 node (not in the paper): ``repro ros``, the ``ros`` extra.

``repro.ros.node`` holds the node; this package imports ROS only there, so the rest of the
project never needs it. ROS 2 comes from the package registry's wheels (``ros-rclpy``,
``ros-nav-msgs``, ...): no system ROS.
"""
