import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))

import support  # noqa: E402

support.leave_the_shell_behind()     # a sourced ROS install, the user's ROS_DOMAIN_ID


def pytest_configure(config):
    support.end_spawned_at_exit()
