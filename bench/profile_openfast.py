"""Where OpenFAST's time goes (issue 28 item 5): one ITI-barge run of the cached library, no
ROS (the plant's child process stepping it with held commands), sampled by Linux `perf`
(cpu-clock: works in a VM without hardware counters), its samples summed by OpenFAST module
from the symbol names (gfortran's `__<module>_MOD_<routine>`; MAP++'s C functions, BLAS and
LAPACK, libm, libgfortran and Python by their library). A flat profile: the build has no frame
pointers, so a routine's own time, not its callees', is what each line holds.

Usage: profile_openfast.py [--duration 600] [--sea-state 5]   (needs `perf`: Debian's linux-perf)
"""

from __future__ import annotations

import argparse
import collections
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

# module prefix (gfortran's module name, lower case) -> the OpenFAST module it belongs to;
# the *_types modules (the registry's copy/pack routines) to their module too.
MODULES = {
    "ElastoDyn": ("elastodyn", "ed_"),
    "AeroDyn (BEMT, UA, airfoils)": ("aerodyn", "bemt", "dbemt", "unsteadyaero", "airfoilinfo", "fvw",
                                     "aeroacoustics"),
    "InflowWind": ("inflowwind", "ifw_"),
    "HydroDyn": ("hydrodyn", "morison", "wamit", "conv_radiation", "ss_radiation", "ss_excitation"),
    "SeaState (wave field)": ("seastate", "seast_", "waves", "gridinterp", "userwaves", "current"),
    "MAP++": ("map",),
    "ServoDyn": ("servodyn", "bladedinterface", "strucctrl", "pitchcntrl"),
    "glue (solver, mapping, meshes)": ("fast_", "glue", "modglue", "modmesh", "modvar", "modreg"),
    "NWTC library": ("nwtc_",),
}
LIBRARIES = {"libblas": "BLAS / LAPACK", "liblapack": "BLAS / LAPACK", "libm": "libm",
             "libgfortran": "libgfortran (I/O, array copies)", "libc": "libc (memcpy, malloc)",
             "python": "Python (the child's loop)", "kernel": "kernel"}
TOP = 15
STEPPER = """
import sys, time
from fowt_sim.core.openfast.deck import DEFAULT_DECK
from fowt_sim.core.openfast.options import OpenFastConfig, sea_and_wind
from fowt_sim.core.openfast.plant import OpenFastPlant
from fowt_sim.core.params import load_params
from fowt_sim.core.scenario import Scenario, ScenarioConfig
duration, sea_state, folder = float(sys.argv[1]), int(sys.argv[2]), sys.argv[3]
params = load_params(None)
scenario = Scenario(ScenarioConfig(sea_state=sea_state, wind=14.0, seed=1, duration=duration), params)
config = OpenFastConfig(str(DEFAULT_DECK), folder, None, *sea_and_wind(scenario, duration, "jonswap"))
start = time.perf_counter()
with OpenFastPlant(params, config, 0.05, duration) as plant:
    for _ in range(int(round(duration / 0.05))):
        plant.step(0.0, 0.0, 0.0, 8.0, 43.09)
print(f"wall {time.perf_counter() - start:.1f} s", file=sys.stderr)
"""


def module_of(dso: str, symbol: str) -> str:
    """The OpenFAST module (or library) a sample's symbol belongs to."""
    found = re.match(r"__([a-z0-9_]+?)_MOD_", symbol)
    name = found.group(1) if found else symbol.lower().lstrip("_")
    if "openfastlib" in dso:
        if name.endswith("_types"):
            return "registry types (Copy/Destroy/Pack of each module's data)"
        for module, prefixes in MODULES.items():
            if any(name.startswith(p) for p in prefixes):
                return module
        return "MAP++" if not found else f"other OpenFAST ({name})"
    for key, label in LIBRARIES.items():
        if key in dso:
            return label
    return f"other ({dso})"


def samples(report: str) -> list[tuple[float, str, str]]:
    """perf report --sort dso,sym lines ("  12.34%  lib.so  [.] symbol"): (share, dso, symbol)."""
    found = (re.match(r"\s*([\d.]+)%\s+(\S+)\s+\[[.k]\]\s+(\S+)", line) for line in report.splitlines())
    return [(float(m.group(1)), m.group(2), m.group(3)) for m in found if m]


def shares(rows) -> dict[str, float]:
    """The samples summed by module."""
    total: dict[str, float] = collections.defaultdict(float)
    for share, dso, symbol in rows:
        total[module_of(dso, symbol)] += share
    return dict(sorted(total.items(), key=lambda kv: -kv[1]))


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=600.0)
    parser.add_argument("--sea-state", type=int, default=5)
    args = parser.parse_args(argv)
    if shutil.which("perf") is None:
        print("profile_openfast: no `perf` (Debian: apt-get install linux-perf)", file=sys.stderr)
        return 2
    with tempfile.TemporaryDirectory(prefix="profile-openfast-") as folder:
        data = Path(folder) / "perf.data"
        subprocess.run(["perf", "record", "-q", "-e", "cpu-clock", "-F", "999", "-o", str(data), "--",
                        sys.executable, "-c", STEPPER, str(args.duration), str(args.sea_state),
                        str(Path(folder) / "run")], check=True)
        report = subprocess.run(["perf", "report", "-i", str(data), "--stdio", "--sort", "dso,sym",
                                 "--no-children"], check=True, capture_output=True, text=True).stdout
    print(f"\n{args.duration:g} s of the ITI barge at SSN {args.sea_state}, 14 m/s, held commands "
          "(perf cpu-clock samples, self time):\n\n| module | share of samples |\n|---|---|")
    rows = samples(report)
    for module, share in shares(rows).items():
        if share >= 0.1:
            print(f"| {module} | {share:.1f} % |")
    print("\nThe routines with the most samples:\n\n| routine | library | share |\n|---|---|---|")
    for share, dso, symbol in rows[:TOP]:
        print(f"| `{symbol}` | {Path(dso).name} | {share:.1f} % |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
