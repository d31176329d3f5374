"""rosbag2-compatible MCAP recording and reading without ROS (no rclpy import here).

`schema`: rosbag2's `ros2msg` definitions from the installed `.msg` files; `writer`: the
MCAP writer; `scan`: one checked pass over a file (CRCs, where it is cut short or damaged);
`reader`: raw/decoded messages and FOWT runs as numpy arrays; `repair.repair`: a cut-short
file rewritten with its summary and footer.
"""

from .definitions import get_message_class, message_definition
from .reader import MissingTopicsError, Run, bag_files, check, iter_raw, read_messages, read_run
from .scan import FileReport, McapFileError
from .writer import McapWriter, qos_dict, qos_to_yaml

__all__ = ["FileReport", "McapFileError", "McapWriter", "MissingTopicsError", "Run", "bag_files",
           "check", "get_message_class", "iter_raw", "message_definition", "qos_dict",
           "qos_to_yaml", "read_messages", "read_run"]
