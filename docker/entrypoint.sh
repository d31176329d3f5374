#!/bin/bash
# Source ROS 2 and the FOWT workspace, then run the given command (ros2 run/launch, fowt, bash).
set -e
source /opt/ros/jazzy/setup.bash
source /fowt/ros2_ws/install/setup.bash
exec "$@"
