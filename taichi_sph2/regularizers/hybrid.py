"""``hybrid``: the conditioning rule where the stencil is ill-conditioned, GCV elsewhere
(issue #9 candidate).

Why: in the oracle study the conditioning rule (:mod:`~taichi_sph2.regularizers.conditioning`)
wins near the breakdown of the full inverse, where sigma_min(M_i) collapses and the data
cannot tell signal from amplified truncation error, while GCV on the per-neighbour system
(:mod:`~taichi_sph2.regularizers.gcv`) often beats the best fixed lambda later, when the layout
is disordered but well-posed, yet fails badly at the breakdown. So, per particle:

    sigma_min(M_i) <  tau sigma_0:  x = (M^T M + lam I)^-1 (M^T + lam H0^-1) y,
                                    lam = strength sigma_0^2 (1 - sigma_min^2 / (tau sigma_0)^2)
    otherwise:                      the GCV ridge of the per-neighbour system.

Nonlinear in y (GCV): inside the pressure solve the operators service substitutes the paper's
memoryless rule (docs/regularizers.md §1.4).
"""

import numpy as np
import taichi as ti

from taichi_sph2.linalg.dense import gauss_jordan, singular_value_range
from taichi_sph2.operators.flags import SINGULAR_TOL
from taichi_sph2.regularizers.base import check_options
from taichi_sph2.regularizers.gcv import GeneralisedCrossValidation


@ti.data_oriented
class HybridConditioningGCV(GeneralisedCrossValidation):
    name = "hybrid"
    hybrid = True
    option_keys = ("tau", "strength", "lam_min", "lam_max", "n_grid")

    def __init__(self, dim: int, tau: float = 0.1, strength: float | None = None,
                 lam_min: float = 1e-10, lam_max: float = 1.0, n_grid: int = 41, **extra):
        check_options(self.name, extra, ())
        super().__init__(dim, lam_min=lam_min, lam_max=lam_max, n_grid=n_grid)
        if not (np.isfinite(tau) and tau > 0):
            raise ValueError(f"regularizer.tau={tau} must be > 0")
        self.tau = float(tau)
        self.strength = tau * tau / 4.0 if strength is None else float(strength)
        if not (np.isfinite(self.strength) and self.strength >= 0):
            raise ValueError(f"regularizer.strength={strength} must be >= 0")
        self.sigma0 = None  # set from H0 by the caller

    def params(self) -> np.ndarray:
        if self.sigma0 is None:
            raise RuntimeError("HybridConditioningGCV.sigma0 must be set from H0 before use")
        return np.concatenate([super().params(),
                               [self.tau * self.sigma0, self.strength * self.sigma0**2]])

    @ti.func
    def operator(self, i, M, H0, H0inv, p: ti.template(), aux_in: ti.template(), aux_out: ti.template()):
        smin, _ = singular_value_range(M)
        lam = p[4] * ti.max(1.0 - smin * smin / (p[3] * p[3]), 0.0)
        I = ti.Matrix.identity(ti.f64, self.n)
        R, rel = gauss_jordan(M.transpose() @ M + lam * I, M.transpose() + lam * H0inv)
        singular = 0
        if not (rel > SINGULAR_TOL):
            R = H0inv
            singular = 1
        return R, lam, singular
