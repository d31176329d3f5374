"""Section 6 of the paper as data: frequency response (Fig. 9), root loci (Figs. 10, 11),
the pitch loop on a sea state (Fig. 12), open vs closed runs (Figs. 13, 14) and a
co-design sweep beyond the paper.

python-control's habit: the math lives in `response`, `locus`, `pitch`, `compare` and
`sweep` (no matplotlib imported there); each result has `.to_dict()` (JSON-ready numbers,
units in the key names) and `.plot(path)`, which defers to the matching `*_plot` module.

Units at the boundary are the paper's (Table 1): deg, deg/s, m, kN*m, rad/s, s.
Sign convention: the model's (Eq. 34). Feedback is u - u_nom = -K y; for pitch through
blade pitch on the paper's coefficients that is the damping sense (on OpenFAST's identified
ones the other: fowt_control.design picks it per model).
"""

from .compare import CompareResult, compare_runs, load_run
from .locus import RootLocusResult, root_locus, table3
from .pitch import PitchLoopAnalysis, pitch_loop_analysis
from .response import FrequencyAnalysis, frequency_analysis
from .sweep import SweepResult, parse_grid, sweep

__all__ = [
    "CompareResult",
    "FrequencyAnalysis",
    "PitchLoopAnalysis",
    "RootLocusResult",
    "SweepResult",
    "compare_runs",
    "frequency_analysis",
    "load_run",
    "parse_grid",
    "pitch_loop_analysis",
    "root_locus",
    "sweep",
    "table3",
]
