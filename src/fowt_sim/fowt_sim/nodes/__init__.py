"""The ROS 2 shell of fowt_sim: plant, disturbance, recorder and replayer nodes and the runtime
they share. They translate messages and parameters; the physics is in fowt_sim.core."""

from .runtime import early_stop

# first, before a node module imports rclpy and numpy: a stop during the imports is kept
early_stop.install_if_node_main()
