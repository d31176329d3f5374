"""The ROS 2 shell of fowt_control: the controller node (its hub wind in `hub_wind`, no ROS)
and the container that runs several nodes in one process. The laws they run are in
fowt_control.laws (no rclpy there)."""

from fowt_sim.nodes.runtime import early_stop

# first, before a node module imports rclpy and numpy: a stop during the imports is kept
early_stop.install_if_node_main()
