"""Lifted (block) form of an LTI system without feedthrough, for batches of runs.

    s_{k+1} = A s_k + B v_k,   y_k = C s_k

Over a block of L steps the outputs are y = O s_start + T v (block-Toeplitz T), and the
block starts follow s_{b+1} = A^L s_b + R v_b: one Python iteration per block instead of
per step, and every other product a GEMM. Also: which states and outputs a set of inputs
can reach at all, read off the exact zero pattern of the matrices.
"""

from __future__ import annotations

import numpy as np

BLOCK = 32


def reached(A: np.ndarray, sources) -> list[int]:
    """States driven, directly or through A, by the states `sources` (sorted)."""
    seen = set(int(i) for i in sources)
    frontier = list(seen)
    while frontier:
        new = set(np.flatnonzero(A[:, frontier].any(axis=1)).tolist()) - seen
        seen |= new
        frontier = list(new)
    return sorted(seen)


def support(A, B, C, extra_sources=()) -> tuple[list[int], list[int]]:
    """(states, outputs) that the inputs (and the states `extra_sources`, e.g. a nonzero
    initial state) can move. Every other state stays exactly zero: no reached state is driven
    by one outside the set, and floating-point products with exact zeros stay exact zeros."""
    forward = set(reached(A, set(np.flatnonzero(B.any(axis=1)).tolist()) | set(extra_sources)))
    backward = set(reached(A.T, np.flatnonzero(C.any(axis=0)).tolist()))
    states = sorted(forward & backward)
    outputs = np.flatnonzero(C[:, states].any(axis=1)).tolist() if states else []
    return states, outputs


class Lifted:
    """Block operators of (A, B, C) for blocks of L steps; output columns ordered (output, step)."""

    def __init__(self, A: np.ndarray, B: np.ndarray, C: np.ndarray, L: int = BLOCK):
        n, m, p = A.shape[0], B.shape[1], C.shape[0]
        self.L, self.n, self.m, self.p = L, n, m, p
        powers = [np.eye(n)]
        for _ in range(L):
            powers.append(A @ powers[-1])
        self.AL_T = powers[L].T
        self.R_T = np.concatenate([(powers[L - 1 - t] @ B).T for t in range(L)], axis=0)   # (L m, n)
        self.O_T = np.stack([C @ powers[i] for i in range(L)], axis=-1).transpose(1, 0, 2).reshape(n, p * L)
        markov = [C @ powers[k] @ B for k in range(L - 1)]                                 # (p, m)
        T = np.zeros((L, m, p, L))              # input at step t of a block -> output at step i > t
        for i in range(1, L):
            for t in range(i):
                T[t, :, :, i] = markov[i - 1 - t].T
        self.T_T = T.reshape(L * m, p * L)

    def blocks(self, V: np.ndarray) -> np.ndarray:
        """(S, N, m) inputs as (S, nb, L m) blocks, zero-padded to whole blocks (a view if N fits)."""
        S, N, m = V.shape
        nb = -(-N // self.L)
        if nb * self.L != N or not V.flags.c_contiguous:
            padded = np.zeros((S, nb * self.L, m))
            padded[:, :N] = V
            V = padded
        return V.reshape(S, nb, self.L * m)

    def starts(self, blocks: np.ndarray, s0: np.ndarray) -> np.ndarray:
        """(S, nb, n) state at the start of every block, from (S, nb, L m) blocks and (S, n) s0."""
        S, nb, _ = blocks.shape
        drive = blocks.reshape(S * nb, self.L * self.m) @ self.R_T
        drive = drive.reshape(S, nb, self.n).transpose(1, 0, 2).copy()     # one block's runs contiguous
        x = np.array(s0, dtype=float)
        for b in range(nb):
            x_next = x @ self.AL_T
            x_next += drive[b]
            drive[b] = x                 # the block's own start replaces its drive term
            x = x_next
        return drive.transpose(1, 0, 2)

    def outputs(self, starts: np.ndarray, blocks: np.ndarray) -> np.ndarray:
        """(..., nb, p, L) outputs of every block from its start state and its inputs."""
        lead = blocks.shape[:-1]
        rows = int(np.prod(lead))
        Y = starts.reshape(rows, self.n) @ self.O_T
        if self.m:
            Y += blocks.reshape(rows, self.L * self.m) @ self.T_T
        return Y.reshape(*lead, self.p, self.L)

    def run(self, V: np.ndarray, s0: np.ndarray) -> np.ndarray:
        """(S, p, N) outputs for (S, N, m) inputs and (S, n) initial states."""
        blocks = self.blocks(V)
        Y = self.outputs(self.starts(blocks, s0), blocks)             # (S, nb, p, L)
        S, nb = blocks.shape[:2]
        return Y.transpose(0, 2, 1, 3).reshape(S, self.p, nb * self.L)[:, :, :V.shape[1]]


def store(dest: np.ndarray, Y: np.ndarray, shared: np.ndarray) -> None:
    """dest (N,) = block outputs Y (nb, L) of one run, unfolded, + shared (N,), without temporaries
    the size of a run beyond the last partial block."""
    N, L = dest.shape[0], Y.shape[1]
    full = N // L
    if full:
        # Splitting one axis is always a view, also for a strided dest: the add writes in place.
        np.add(Y[:full], shared[:full * L].reshape(full, L), out=dest[:full * L].reshape(full, L))
    if N > full * L:
        dest[full * L:] = Y[full, :N - full * L] + shared[full * L:]
