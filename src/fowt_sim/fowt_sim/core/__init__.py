"""The model of the paper and what drives it: parameters, the linear model (Eqs. 26-32), the
plant stepped in time, waves and wind, closed-loop batch runs. numpy/scipy only, no rclpy."""
