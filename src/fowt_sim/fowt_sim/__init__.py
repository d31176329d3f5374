"""FOWT simulator: the ROS-free model core (`core`), the MCAP format core (`mcap_io`) and the
ROS 2 nodes around them (`nodes`). Only `nodes` imports rclpy; ARCHITECTURE.md draws the map."""
