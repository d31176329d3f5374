"""The closed-loop step loop over the observable part of the measured outputs.

    y_k     = offsets + Cr z_k + Md_{k-1} + Du u_{k-1}
    u_k     = limits(controller(y_k))            (held between control ticks)
    z_{k+1} = Ar z_k + W_k + Bu u_k

W and Md are the disturbance's precomputed contributions. For a single run the loop
body is generated once for the reduced order (straight-line float arithmetic, a few
microseconds a step); a batch of runs uses numpy arrays over the batch axis instead.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class ReducedLoop:
    Ar: np.ndarray       # (r, r)
    Bu: np.ndarray       # (r, 2)  blade pitch, generator torque
    Cr: np.ndarray       # (p, r)
    Du: np.ndarray       # (p, 2)
    W: np.ndarray        # (S, N, r)
    Md: np.ndarray       # (S, N, p)
    offsets: np.ndarray  # (p,)
    z0: np.ndarray       # (S, r)

    def run_scalar(self, controller, limits, every, dt, op):
        r, p = self.Ar.shape[0], self.Cr.shape[0]
        loop = _scalar_loop(r, p)
        W, Md = self.W[0].tolist(), self.Md[0].tolist()
        N = len(W)
        beta, tau = [0.0] * N, [0.0] * N
        limited = loop(N, W, Md, self.z0[0].tolist(), self.Ar.tolist(), self.Bu.tolist(),
                       self.Cr.tolist(), self.Du.tolist(), self.offsets.tolist(),
                       controller.update, limits.apply if limits else None, every, dt,
                       op["blade_pitch"], op["generator_torque"], beta, tau)
        return np.array([beta]), np.array([tau]), {"limited_steps": limited}

    def run_batch(self, controller, limits, every, dt, op):
        S, N, r = self.W.shape
        z = self.z0.T.copy()                         # (r, S)
        W = np.moveaxis(self.W, 2, 0)                # (r, S, N)
        Md = np.moveaxis(self.Md, 2, 0)              # (p, S, N)
        beta0, tau0 = op["blade_pitch"], op["generator_torque"]
        beta, tau = np.empty((S, N)), np.empty((S, N))
        b_app, t_app = np.full(S, beta0), np.full(S, tau0)
        u = np.zeros((2, S))
        md_prev = np.zeros_like(Md[:, :, 0])
        off = self.offsets[:, None]
        for k in range(N):
            y = off + self.Cr @ z + md_prev + self.Du @ u
            if k % every == 0:
                b_cmd, t_cmd = controller.update(k * dt, list(y))
                b_cmd, t_cmd = np.broadcast_to(b_cmd, (S,)), np.broadcast_to(t_cmd, (S,))
            if limits:
                b_app, t_app = limits.apply_array(b_cmd, t_cmd, b_app, t_app, dt)
            else:
                b_app, t_app = b_cmd, t_cmd
            beta[:, k], tau[:, k] = b_app, t_app
            u[0], u[1] = b_app - beta0, t_app - tau0
            z = self.Ar @ z + W[:, :, k] + self.Bu @ u
            md_prev = Md[:, :, k]
        return beta, tau, {}


_LOOPS: dict = {}


def _scalar_loop(r: int, p: int):
    """Compile (once per order) the loop with every sum written out over named floats."""
    if (r, p) in _LOOPS:
        return _LOOPS[(r, p)]
    z = [f"z{i}" for i in range(r)]
    lines = [
        "def loop(N, W, Md, z_init, A, Bu, C, Du, off, update, apply, every, dt, beta0, tau0, beta, tau):",
        f"    {', '.join(z)}, = z_init",
    ]
    for i in range(r):
        lines.append(f"    {', '.join(f'a{i}_{j}' for j in range(r))}, = A[{i}]")
        lines.append(f"    bb{i}, bt{i} = Bu[{i}]")
    for i in range(p):
        lines.append(f"    {', '.join(f'c{i}_{j}' for j in range(r))}, = C[{i}]")
        lines.append(f"    db{i}, dt{i} = Du[{i}]")
        lines.append(f"    o{i} = off[{i}]")
    lines += [
        f"    md = [0.0] * {p}",
        "    ub = ut = 0.0",
        "    b_app, t_app = beta0, tau0",
        "    limited = 0",
        "    for k in range(N):",
    ]
    for i in range(p):
        terms = " + ".join(f"c{i}_{j} * z{j}" for j in range(r))
        lines.append(f"        y{i} = o{i} + md[{i}] + db{i} * ub + dt{i} * ut + {terms}")
    lines += [
        "        if k % every == 0:",
        f"            b_cmd, t_cmd = update(k * dt, ({''.join(f'y{i}, ' for i in range(p))}))",
        "        if apply is None:",
        "            b_app, t_app = b_cmd, t_cmd",
        "        else:",
        "            b_app, t_app, flags = apply(b_cmd, t_cmd, b_app, t_app, dt)",
        "            if flags:",
        "                limited += 1",
        "        beta[k] = b_app",
        "        tau[k] = t_app",
        "        ub = b_app - beta0",
        "        ut = t_app - tau0",
        "        w = W[k]",
    ]
    new = [f"w[{i}] + bb{i} * ub + bt{i} * ut + " + " + ".join(f"a{i}_{j} * z{j}" for j in range(r))
           for i in range(r)]
    lines.append(f"        {', '.join(z)}, = {', '.join(new)},")
    lines += ["        md = Md[k]", "    return limited"]
    namespace: dict = {}
    exec(compile("\n".join(lines), f"<closed loop r={r} p={p}>", "exec"), namespace)  # noqa: S102
    _LOOPS[(r, p)] = namespace["loop"]
    return _LOOPS[(r, p)]
