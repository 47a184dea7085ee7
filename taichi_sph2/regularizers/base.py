"""The regularizer slot of the second-derivative solve (formulation.md §3.4 step 3, §6).

A regularizer is a policy object injected into :class:`~taichi_sph2.operators.sph2.SPH2Engine`
and selected at compile time (``ti.template()``). It turns the per-particle moment matrix
``H = M_i`` into a solve operator ``R_i`` so that ``x_i = R_i y_i (+ b_i)`` for every field
sharing the layout. Its numeric parameters (lambda, kappa_lambda, ...) are returned by
:meth:`Regularizer.params` and travel to the kernel as an ndarray argument, so sweeping them
never recompiles; only its *structure* (form, prior, Gamma) is compile-time.

Subclasses implement ``@ti.func operator(self, M, H0, H0inv, p) -> (R, lam, singular)``.
"""

import numpy as np
import taichi as ti

from taichi_sph2.linalg.dense import gauss_jordan
from taichi_sph2.operators.flags import SINGULAR_TOL


class Regularizer:
    """Base class. ``name`` is the config/API name; ``affine`` regularizers add ``b_i``."""

    name = "base"
    affine = False
    #: option keys accepted by the constructor (the Hydra group ``regularizer/`` uses the same)
    option_keys: tuple[str, ...] = ()

    def __init__(self, dim: int):
        self.dim = dim
        self.n = dim * (dim + 1) // 2

    def params(self) -> np.ndarray:
        """Run-time parameters (kernel argument); at least one entry."""
        return np.zeros(1)

    def static_key(self) -> tuple:
        """What fixes the compiled code: two regularizers with equal keys share kernels."""
        return (type(self).__name__, self.dim)

    @ti.func
    def direct(self, A, H0inv):
        """``A^-1`` with the lattice fallback: returns ``(A^-1 or H0^-1, singular)``."""
        R, rel = gauss_jordan(A, ti.Matrix.identity(ti.f64, A.n))
        singular = 0
        if not (rel > SINGULAR_TOL):  # also catches NaN
            R = H0inv
            singular = 1
        return R, singular


def check_options(name: str, options: dict, allowed: tuple[str, ...]) -> None:
    unknown = sorted(set(options) - set(allowed))
    if unknown:
        raise ValueError(
            f"regularizer {name!r} got unknown option(s) {unknown}; allowed: {sorted(allowed)}"
        )
