"""Offline identification of Eqs. (26)-(32) from a run (section 5.3 of the paper). ROS-free.

    from fowt_control.identification import identify
    res = identify("run.out", train=(200, 700), validate=(700, 1200), method="oe")
    print(res.coefficient_table()); print(res.fit_table()); res.save("identified.yaml")
"""

from .arx import IdentificationError
from .core import EquationResult, IdentificationResult, assemble, identify
from .data import DataError, Series, load_series, parse_window
from .equations import fit_percent, rmse

__all__ = ["identify", "IdentificationResult", "EquationResult", "assemble", "IdentificationError",
           "DataError", "Series", "load_series", "parse_window", "fit_percent", "rmse"]
