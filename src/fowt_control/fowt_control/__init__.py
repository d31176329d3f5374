"""FOWT control: laws (no rclpy), identification, analysis, studies and the report; the
controller node and container (`nodes`), and the graph launch (`bringup`)."""
