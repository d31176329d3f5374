"""Deprecated name of the FOWT graph launch: use `ros2 launch fowt_control fowt.launch.py`.

Launching moved to fowt_control, the package that depends on all the others (fowt_sim's
nodes cannot depend on the controller they start). This file forwards to the new one with
the same arguments for one release and goes in 0.3; fowt_sim does not declare fowt_control,
so it only works where fowt_control is installed beside it.
"""

from pathlib import Path

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import IncludeLaunchDescription, LogInfo
from launch.launch_description_sources import PythonLaunchDescriptionSource


def generate_launch_description():
    moved = Path(get_package_share_directory("fowt_control")) / "launch" / "fowt.launch.py"
    return LaunchDescription([
        LogInfo(msg="fowt_sim.launch.py is deprecated and goes in 0.3: "
                    "use `ros2 launch fowt_control fowt.launch.py` (same arguments)"),
        IncludeLaunchDescription(PythonLaunchDescriptionSource(str(moved))),
    ])
