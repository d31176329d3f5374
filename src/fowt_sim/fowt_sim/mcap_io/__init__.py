"""rosbag2-compatible MCAP recording and reading without ROS (no rclpy import here).

`schema`: rosbag2's `ros2msg` definitions from the installed `.msg` files; `writer`: the
MCAP writer; `reader`: raw/decoded messages and FOWT runs as numpy arrays.
"""

from .reader import MissingTopicsError, Run, bag_files, iter_raw, read_messages, read_run
from .schema import get_message_class, message_definition
from .writer import McapWriter, qos_dict, qos_to_yaml

__all__ = ["McapWriter", "MissingTopicsError", "Run", "bag_files", "get_message_class",
           "iter_raw", "message_definition", "qos_dict", "qos_to_yaml", "read_messages",
           "read_run"]
