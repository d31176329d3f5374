"""The ROS 2 shell of fowt_sim: plant, disturbance, recorder and replayer nodes and the runtime
they share. They translate messages and parameters; the physics is in fowt_sim.core."""
