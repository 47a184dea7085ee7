"""Taylor-Green scenes (docs/isph.md §10): ``taylor_green`` (dynamic ISPH, the paper's
experiment) and ``taylor_green_kinematic`` (exact advection, docs/metrics.md §3.2). Both start from the
cell-centred lattice ``x_i = -1 + (i + 1/2) dx`` on the periodic box [-1, 1]^2 with
``V = dx^2``; the velocity starts exact, the pressure from the exact field at t = 0."""

import numpy as np

from taichi_sph2.analytic.taylor_green import TaylorGreen
from taichi_sph2.particles.domain import Domain
from taichi_sph2.particles.lattice import lattice
from taichi_sph2.scenes.base import SceneSetup


def setup(cfg: dict) -> SceneSetup:
    dx = float(cfg["dx"])
    n = int(round(2.0 / dx))
    if abs(n * dx - 2.0) > 1e-9:
        raise ValueError(f"scene.dx={dx} must divide the box length 2")
    tg = TaylorGreen(U=float(cfg["U"]), nu=float(cfg["nu"]), k=float(cfg["k"]),
                     rho=float(cfg.get("rho", 1.0)))
    x = lattice([n, n], dx, lower=[-1.0, -1.0])
    domain = Domain(2, (-1.0, -1.0), (2.0, 2.0), (True, True))
    return SceneSetup(
        x=x, V=np.full(len(x), dx * dx), domain=domain, exact=tg, dx=dx, t_end=float(cfg["t_end"]),
        initial={"u": lambda x: tg.velocity(x, 0.0), "p": lambda x: tg.pressure(x, 0.0)},
    )
