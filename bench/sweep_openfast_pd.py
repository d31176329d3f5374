"""Issue 26, item 4: pitch PDs on OpenFAST itself, a grid of gains (and signs) on one sea and
steady wind, torque held; does any PD within the actuator limits cut the platform-pitch std by
25 %? Prints a table (one row per PD, open loop first) and writes it as JSON.

    bench/sweep_openfast_pd.py [--params FILE] [--duration 400] [--from 150] [--seed 2]
                               [--grid KP:KD,...] [--workers 2] [--json FILE]

OpenFAST stepped by the core (`run_plant`, no ROS: the plant and law are the same as through
the graph, which the lockstep tests hold equal to 1e-9), each run in its own OpenFAST process,
`--workers` at a time. The PD is laws.PitchPD on the parameter file's operating point, within
its actuator limits (blade pitch +/-8 deg around nominal, 8 deg/s).
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

from fowt_control.analysis.verify import run_metrics
from fowt_control.laws import make_law
from fowt_sim.core.disturbances import sea_state
from fowt_sim.core.openfast.deck import DEFAULT_DECK, find_fst
from fowt_sim.core.openfast.options import OpenFastConfig, sea_and_wind
from fowt_sim.core.openfast.plant import OpenFastPlant
from fowt_sim.core.params import load_params
from fowt_sim.core.scenario import Scenario, ScenarioConfig
from fowt_sim.core.simulate import run_plant

# (kp, kd) deg/deg, deg/(deg/s): the design's sign (-) at Table 3's gain, more damping (kd),
# less stiffness (kp), and the paper's sign (+) for reference
GRID = "-1.12:-1.12,0:-1.12,0:-2.24,-1.12:-2.24,0:-3.36,-0.56:-3.36,0:-4.48,1.12:1.12"


def one_run(params, gains, args, run_dir: Path) -> dict:
    hs, tp = sea_state(args.sea_state).hs, sea_state(args.sea_state).tp
    config = ScenarioConfig(sea_state=None, hs=hs, tp=tp, heading=30.0, wind=args.wind, seed=args.seed,
                            duration=args.duration)
    scenario = Scenario(config, params)
    n = int(round(args.duration / args.dt))
    plant_config = OpenFastConfig(str(find_fst(DEFAULT_DECK)[0]), str(run_dir), None,
                                  *sea_and_wind(scenario, args.duration))
    law = None if gains is None else make_law("pd", params, args.dt, kp=gains[0], kd=gains[1])
    start = time.perf_counter()
    with OpenFastPlant(params, plant_config, args.dt, args.duration) as plant:
        r = run_plant(plant, scenario.inputs(n, args.dt), law)
    m = run_metrics(r.time, r["pitch"], r["rotor_speed"], r["blade_pitch"], r["generator_torque"],
                    r.inputs.wave_elevation, params.gyroscopic["gearbox_ratio"], args.t_from)
    return {"kp": None if gains is None else gains[0], "kd": None if gains is None else gains[1],
            **m, "wall_s": time.perf_counter() - start}


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--params", default="nrel5mw_itibarge_openfast.yaml")
    p.add_argument("--duration", type=float, default=400.0)
    p.add_argument("--from", dest="t_from", type=float, default=150.0)
    p.add_argument("--dt", type=float, default=0.05)
    p.add_argument("--sea-state", type=int, default=6)
    p.add_argument("--wind", type=float, default=14.0)
    p.add_argument("--seed", type=int, default=2)
    p.add_argument("--grid", default=GRID, help="KP:KD pairs, comma-separated")
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--json", default=None, help="write the rows here, each as it comes (JSON lines)")
    p.add_argument("--no-open", dest="open_loop", action="store_false",
                   help="leave the open-loop run out (ratios then against --open-std)")
    p.add_argument("--open-std", type=float, default=None, help="open loop's pitch std [deg], with --no-open")
    args = p.parse_args()
    params = load_params(args.params)
    grid = [None] * args.open_loop + [tuple(float(v) for v in pair.split(":"))
                                      for pair in args.grid.split(",")]

    def run(i_gains):
        row = one_run(params, i_gains[1], args, Path(tmp) / f"run{i_gains[0]}")
        if args.json:       # (a row as soon as it is there: a stopped sweep keeps what it ran)
            with open(args.json, "a") as f:
                f.write(json.dumps(row) + "\n")
        return row

    with tempfile.TemporaryDirectory() as tmp, ThreadPoolExecutor(args.workers) as pool:
        rows = list(pool.map(run, enumerate(grid)))
    base = rows[0]["pitch_std"] if args.open_loop else args.open_std
    print(f"OpenFAST, SSN {args.sea_state}, {args.wind:g} m/s steady, seed {args.seed}, "
          f"{args.t_from:g}-{args.duration:g} s, params {args.params}")
    print("| kp | kd | pitch std [deg] | ratio | max abs pitch [deg] | rotor mean [rpm] | power [MW] "
          "| blade pitch min-max [deg] |")
    print("|---|---|---|---|---|---|---|---|")
    for r in rows:
        print(f"| {r['kp'] if r['kp'] is not None else 'open'} | {r['kd'] if r['kd'] is not None else ''} "
              f"| {r['pitch_std']:.3f} | {r['pitch_std'] / base:.3f} | {r['pitch_max_abs']:.2f} "
              f"| {r['rotor_speed_mean']:.2f} | {r['power_mean']:.2f} "
              f"| {r['blade_pitch_min']:.1f}-{r['blade_pitch_max']:.1f} |")


if __name__ == "__main__":
    main()
