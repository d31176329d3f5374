"""A linear control law (`LinearLaw`) and the model solved as one LTI closed loop, for a
batch of runs.

The loop's state is s = [z; u_prev; d_prev; 1]: the observable part z of the measured and
requested outputs, the commands held over the last step, the last disturbance (the
measured velocity at t_k carries v_{k-1}, see plant.py) and a constant for the law's
offset. Its outputs at t_k, the commands u_k and the requested outputs, then read the
state alone, so the lifted product needs no feedthrough.

By superposition the response is the part every run shares (initial state, constant,
inputs without a batch axis: computed once) plus a per-run part that involves only the
states the per-run inputs reach and the outputs they move (for the pitch PD and waves:
four states, blade pitch and pitch). Runs are processed a few at a time so the
intermediate arrays stay in cache; only the results are run-sized.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .actuators import max_step
from .lifted import Lifted, store, support

RECURSION_RUNS = 128     # runs whose block starts are stepped together (Python loop cost)
OUTPUT_RUNS = 8          # runs whose outputs and limit checks are formed together (cache)


@dataclass
class LinearLaw:
    """u = u0 + K (y - y_ref) with the law's own range and rate limits (absolute units).

    A control law offers this through `linear()` so the simulator can solve the closed
    loop as one LTI system and use the step loop only where a limit acts.
    """

    K: np.ndarray                 # (2, p): blade pitch, generator torque <- measured outputs
    u0: tuple                     # (deg, kN*m)
    y_ref: np.ndarray             # (p,)
    beta_range: tuple = (-np.inf, np.inf)
    tau_range: tuple = (-np.inf, np.inf)
    beta_rate: float = np.inf     # per s
    tau_rate: float = np.inf

    def within(self, beta, tau, dt) -> np.ndarray:
        """Per run: would none of the law's own limits act? (no rate limit on its first call;
        a (1, N) row broadcasts against the other command's runs)"""
        eps = 1e-12
        return ((beta.min(-1) >= self.beta_range[0]) & (beta.max(-1) <= self.beta_range[1])
                & (tau.min(-1) >= self.tau_range[0]) & (tau.max(-1) <= self.tau_range[1])
                & (max_step(beta) <= self.beta_rate * dt + eps)
                & (max_step(tau) <= self.tau_rate * dt + eps))


@dataclass
class LoopSystem:
    A: np.ndarray        # (ns, ns)
    B: np.ndarray        # (ns, md) disturbance columns
    C: np.ndarray        # (2 + q, ns): commands, then requested outputs (deviations)
    s0: np.ndarray       # (S or 1, ns)


def loop_system(Ar, Br, Cr, Dr, n_measured, law, offsets, u_op, z0) -> LoopSystem:
    """The closed loop on the observable part (Ar, Br, Cr, Dr: rows are the measured outputs,
    then the requested ones; input columns the disturbances, then the two commands)."""
    r, md = Ar.shape[0], Br.shape[1] - 2
    K = np.asarray(law.K, dtype=float)
    c = np.asarray(law.u0, dtype=float) - u_op + K @ (offsets - np.asarray(law.y_ref, dtype=float))
    iu, i1 = slice(r, r + 2), r + 2 + md
    ns = i1 + 1
    Cm, Dm = Cr[:n_measured], Dr[:n_measured]
    G = np.zeros((2, ns))                                  # u_k = G s_k
    G[:, :r] = K @ Cm
    G[:, iu] = K @ Dm[:, md:]
    G[:, r + 2:i1] = K @ Dm[:, :md]
    G[:, i1] = c
    A = np.zeros((ns, ns))
    A[:r] = Br[:, md:] @ G
    A[:r, :r] += Ar
    A[iu] = G
    A[i1, i1] = 1.0
    B = np.zeros((ns, md))
    B[:r] = Br[:, :md]
    B[r + 2:i1] = np.eye(md)
    Cq, Dq = Cr[n_measured:], Dr[n_measured:]
    C = np.vstack([G, np.hstack([Cq, Dq[:, md:], Dq[:, :md], np.zeros((len(Cq), 1))])])
    s0 = np.zeros((len(z0), ns))
    s0[:, :r] = z0
    s0[:, i1] = 1.0
    return LoopSystem(A, B, C, s0)


def solve(system: LoopSystem, per_run: np.ndarray, run_cols, shared: np.ndarray, shared_cols,
          results, check):
    """Fill `results` with the absolute outputs and return, per run, what `check` says of them.

    per_run: (S, N, len(run_cols)) disturbance columns with a batch axis; shared: (N,
    len(shared_cols)) the others. results: one (dest (S, N) array or view, offset) per row of
    system.C. check(*rows) gets the rows of every dest for a few runs (a single row where
    all runs share it) and returns one bool per run (broadcast).
    """
    S, N = per_run.shape[0], per_run.shape[1]
    x0_per_run = system.s0.shape[0] > 1
    sources = np.flatnonzero(system.s0.any(axis=0)[:-1]).tolist() if x0_per_run else []
    base = _shared_part(system, shared, shared_cols, x0_per_run, N)        # (p, N)
    states, live = support(system.A, system.B[:, run_cols], system.C, sources)
    for row, (dest, offset) in enumerate(results):
        if row not in live:
            dest[...] = base[row] + offset      # no per-run part: every run the same
    ok = np.empty(S, dtype=bool)

    def checked(j0, j1):
        # An output without a per-run part is checked on one row: the same for every run.
        return check(*(dest[j0:j1] if row in live else dest[j0:j0 + 1]
                       for row, (dest, _) in enumerate(results)))

    if not live:                                    # e.g. one run: every input is shared
        for j0 in range(0, S, OUTPUT_RUNS):
            ok[j0:j0 + OUTPUT_RUNS] = checked(j0, min(S, j0 + OUTPUT_RUNS))
        return ok
    lifted = Lifted(system.A[np.ix_(states, states)], system.B[np.ix_(states, run_cols)],
                    system.C[np.ix_(live, states)])
    shared_live = [base[row] + results[row][1] for row in live]
    for i0 in range(0, S, RECURSION_RUNS):
        i1 = min(S, i0 + RECURSION_RUNS)
        blocks = lifted.blocks(per_run[i0:i1])
        # (the constant state is never among `states`: the shared part carries it)
        s0 = system.s0[i0:i1, states] if x0_per_run else np.zeros((i1 - i0, len(states)))
        starts = lifted.starts(blocks, s0)
        for j0 in range(i0, i1, OUTPUT_RUNS):
            j1 = min(i1, j0 + OUTPUT_RUNS)
            Y = lifted.outputs(starts[j0 - i0:j1 - i0], blocks[j0 - i0:j1 - i0])   # (runs, nb, p, L)
            for s in range(j0, j1):
                for k, row in enumerate(live):
                    store(results[row][0][s], Y[s - j0, :, k], shared_live[k])
            ok[j0:j1] = checked(j0, j1)
    return ok


def _shared_part(system: LoopSystem, shared, shared_cols, x0_per_run, N) -> np.ndarray:
    """(p, N) response to the constant, the shared inputs and (unless per run) the initial state."""
    s0 = system.s0[:1].copy()
    if x0_per_run:
        s0[:, :-1] = 0.0
    lifted = Lifted(system.A, system.B[:, shared_cols], system.C)
    return lifted.run(shared[None], s0)[0]
