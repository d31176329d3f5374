"""The ROS 2 shell of fowt_control: the controller node (its hub wind in `hub_wind`, no ROS)
and the container that runs several nodes in one process. The laws they run are in
fowt_control.laws (no rclpy there)."""

# First, before a node module imports rclpy and numpy: importing fowt_sim.nodes installs, in a
# node process, the handler that keeps a stop during the imports (runtime.early_stop).
import fowt_sim.nodes  # noqa: F401
