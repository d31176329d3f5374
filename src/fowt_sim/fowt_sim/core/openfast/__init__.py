"""OpenFAST beside the linear model: its text output (`outfile`: read a `.out` and map its
channels to the model's signals), and OpenFAST itself as a plant (`plant`: a run made of
`options`, its deck prepared by `deck`, the library bound by `library` and held by the child
process `child`, which `process` starts and talks to through `protocol`). ROS-free; only
`library` loads the OpenFAST library, and only in the child process."""

from .outfile import CHANNEL_MAP, OpenFastError, OutFile, read_out

__all__ = ["CHANNEL_MAP", "OpenFastError", "OutFile", "read_out"]
