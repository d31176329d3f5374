"""Control-oriented FOWT model core (no ROS imports here) and the ROS nodes around it."""
