"""``taylor_green_kinematic``: the kinematic surrogate of the paper's experiment
(formulation.md §9.1.6).

Particles start on the lattice ``x_i = -1 + (i + 1/2) dx`` of the periodic box [-1, 1]^2 and are
advected by the *exact* Taylor-Green velocity (RK4, fixed dt); the SPH(1)/SPH(2) operators are
applied to the exact velocity at the particle positions. This isolates the operator error from
solver feedback: without regularization the full inverse breaks down near t = 0.29 s, when the
strain near the stagnation points has aligned the neighbours along two lines (§1.3).
"""

import time
from dataclasses import dataclass, field

import numpy as np

from taichi_sph2.analytic.taylor_green import TaylorGreen
from taichi_sph2.metrics import errors as E
from taichi_sph2.particles.lattice import lattice

OUTPUT_TIMES = (0.1, 0.2, 0.29, 0.4, 0.5, 0.75, 1.0)


@dataclass
class KinematicTGVConfig:
    dx: float = 0.05
    h_over_dx: float = 1.2
    U: float = 1.0
    nu: float = 1e-3
    k: float = float(np.pi)
    dt: float = 1e-3
    t_end: float = 1.0
    eval_every: int = 10  # operator evaluations every this many steps (kalman: every step)
    output_times: tuple = OUTPUT_TIMES
    kernel: str = "wendland_c2"
    regularizer: str = "none"
    regularizer_options: dict = field(default_factory=dict)
    diverge_threshold: float = 1e3  # ERR above this (or non-finite) stops the run


def _advect_rk4(tg: TaylorGreen, x, t, dt):
    k1 = tg.velocity(x, t)
    k2 = tg.velocity(x + 0.5 * dt * k1, t + 0.5 * dt)
    k3 = tg.velocity(x + 0.5 * dt * k2, t + 0.5 * dt)
    k4 = tg.velocity(x + dt * k3, t + dt)
    return x + dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)


def metrics_row(tg: TaylorGreen, x, t, res) -> dict:
    """One metrics.csv row from an OperatorResult on the fields (u, v)."""
    F = tg.F(t)
    g_ex = tg.grad_u(x, t)
    lap_ex = tg.laplacian_u(x, t)
    x_ex = tg.x_u(x, t)
    g2, g1 = res.gradient2[:, :, 0], res.gradient1[:, :, 0]
    lap = res.laplacian[:, 0]
    row = {
        "err_grad_vx": E.rel_l2(g2, g_ex),
        "err_grad1_vx": E.rel_l2(g1, g_ex),
        "err_lap_vx": E.rel_l2(lap, lap_ex),
        "err_lap_ni_vx": E.rel_l2(res.laplacian_ni[:, 0], lap_ex),
    }
    row.update(E.summary("e_grad_vx", E.per_particle(g2, g_ex, tg.U * tg.k * F)))
    row.update(E.summary("e_lap_vx", E.per_particle(lap, lap_ex, 2 * tg.U * tg.k**2 * F)))
    for m, name in enumerate(("xx", "yy", "2xy")):
        row[f"err_x_{name}"] = E.rel_l2(res.x[:, m, 0], x_ex[:, m])
    lam, cond = res.lam, res.cond
    row.update(
        lam_median=float(np.median(lam)), lam_p95=float(np.percentile(lam, 95)),
        lam_max=float(np.max(lam)), cond_median=float(np.median(cond)),
        cond_max=float(np.max(cond)), dH_median=float(np.median(res.dH)),
        n_flagged=int(np.count_nonzero(res.flags)),
    )
    return row


def run(cfg: KinematicTGVConfig, on_row=None, should_stop=lambda: False):
    """Run the scene; ``on_row(row)`` is called for every metrics row as soon as it exists.

    Returns ``(status, info)``; status is ``ok``, ``diverged`` or ``interrupted``.
    """
    import taichi_sph2

    tg = TaylorGreen(U=cfg.U, nu=cfg.nu, k=cfg.k)
    n = int(round(2.0 / cfg.dx))
    x = lattice([n, n], cfg.dx, lower=[-1.0, -1.0])
    V = np.full(len(x), cfg.dx**2)
    h = cfg.h_over_dx * cfg.dx
    ids = np.arange(len(x))
    opts = dict(cfg.regularizer_options)
    stateful = cfg.regularizer == "kalman"
    if stateful:
        opts.setdefault("dt", cfg.dt)
    n_steps = int(round(cfg.t_end / cfg.dt))
    out_steps = {int(round(t / cfg.dt)) for t in cfg.output_times if t <= cfg.t_end + 1e-12}
    state = None
    wall_ops = 0.0
    info = {"n_particles": len(x), "n_steps": n_steps}
    t = 0.0
    for step in range(n_steps + 1):
        t = step * cfg.dt
        if should_stop():
            return "interrupted", {**info, "t_stop": t, "reason": "signal"}
        evaluate = stateful or step % cfg.eval_every == 0 or step in out_steps
        if evaluate:
            t0 = time.perf_counter()
            res = taichi_sph2.evaluate_operators(
                x, tg.velocity(x, t), V, h, box=[2.0, 2.0], kernel=cfg.kernel,
                regularizer=cfg.regularizer, regularizer_options=opts, dx=cfg.dx,
                state=state, particle_ids=ids,
            )
            wall_ops += time.perf_counter() - t0
            state = res.state
            if step % cfg.eval_every == 0 or step in out_steps:
                row = {"t": round(t, 12), "step": step, "output": step in out_steps}
                row.update(metrics_row(tg, x, t, res))
                row["wall_ops_s"] = wall_ops
                if on_row:
                    on_row(row)
                bad = not np.isfinite(row["err_grad_vx"]) or not np.isfinite(row["err_lap_vx"])
                if bad or row["err_lap_vx"] > cfg.diverge_threshold:
                    return "diverged", {**info, "t_fail": t,
                                        "reason": "non-finite error" if bad else "error above bound"}
        if step < n_steps:
            x = _advect_rk4(tg, x, t, cfg.dt)
    return "ok", {**info, "wall_ops_s": wall_ops}
