"""A YAML file a user gives (a parameter file, a study, a recording's metadata.yaml), read
with `yaml.safe_load` and refused in one line naming the file: unreadable or not YAML."""

from __future__ import annotations

from pathlib import Path

import yaml

from fowt_msgs_py.checks import InputError


def read_yaml(path, what: str = "file", error: type[InputError] = InputError):
    """The content of the YAML file `path`; `error` ('PATH: cannot read the WHAT (...)', 'PATH:
    not valid YAML (...)') if it cannot be read or parsed."""
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as exc:
        raise error(f"{path}: cannot read the {what} ({exc.strerror or exc})") from None
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise error(f"{path}: not valid YAML ({str(exc).splitlines()[0]})") from None
