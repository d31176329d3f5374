"""Speed of the disturbance generators: per-step scalar calls (what a ROS node does every
10 ms) and batch sampling of a 1200 s run at 100 Hz. Prints a table; not a test.

    python bench/bench_disturbances.py
"""

from __future__ import annotations

import time
import timeit

import numpy as np

from fowt_sim.core.disturbances import (
    HubWind,
    blade_pitch_chirp,
    generator_torque_chirp,
    sea_state,
)

DT, N = 0.01, 120_000  # 1200 s at 100 Hz
SEEDS = 100


def scalar_us(call, number=2000, repeat=7) -> float:
    """Median over repeats of the mean time per call (us)."""
    times = timeit.repeat(call, number=number, repeat=repeat)
    return float(np.median(times)) / number * 1e6


def batch_ms(call, repeat=5) -> float:
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        call()
        times.append(time.perf_counter() - start)
    return float(np.median(times)) * 1e3


def main() -> None:
    waves = sea_state(6).waves(heading_deg=30.0, seed=1)
    wind = HubWind(14.0, steps=((200.0, 1.0), (400.0, -1.0)), turbulence="B", seed=1)
    pitch, torque = blade_pitch_chirp(), generator_torque_chirp()
    t = 123.456
    rows = [
        (f"waves SSN 6 ({waves.omega.size} components)", scalar_us(lambda: waves.elevation(t)),
         scalar_us(lambda: waves.rate(t)), batch_ms(lambda: waves.sample(DT, N))),
        ("waves, dt not dividing the period (chirp-z)", None, None,
         batch_ms(lambda: waves.sample(0.0099, N), repeat=3)),
        ("hub wind, class B turbulence + steps", scalar_us(lambda: wind.speed(t)), None,
         batch_ms(lambda: wind.sample(DT, N))),
        ("blade-pitch chirp", scalar_us(lambda: pitch.value(t)), None, batch_ms(lambda: pitch.sample(DT, N))),
        ("generator-torque chirp", scalar_us(lambda: torque.value(t)), None,
         batch_ms(lambda: torque.sample(DT, N))),
    ]
    many = batch_ms(lambda: waves.sample_many(range(SEEDS), DT, N), repeat=2)
    rows.append((f"waves sample_many, {SEEDS} seeds (per seed)", None, None, many / SEEDS))
    # A repeat period equal to the run length gives a 3x shorter FFT.
    short = sea_state(6).waves(seed=1, duration=1200.0)
    many = batch_ms(lambda: short.sample_many(range(SEEDS), DT, N), repeat=2)
    rows.append(("  same, duration=1200 s (per seed)", None, None, many / SEEDS))

    def cell(x, width):
        return f"{x:{width}.1f}" if x is not None else f"{'-':>{width}s}"

    print(f"{'generator':50s} {'scalar us':>10s} {'rate us':>8s} {'1200 s @ 100 Hz ms':>19s}")
    for name, value_us, rate_us, sample_ms in rows:
        print(f"{name:50s} {cell(value_us, 10)} {cell(rate_us, 8)} {cell(sample_ms, 19)}")


if __name__ == "__main__":
    main()
