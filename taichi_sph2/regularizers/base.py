"""The regularizer slot of the second-derivative solve (docs/regularizers.md §1).

A regularizer is a policy object injected into :class:`~taichi_sph2.operators.sph2.SPH2Engine`
and selected at compile time (``ti.template()``). It turns the per-particle moment matrix
``H = M_i`` into a solve operator ``R_i`` so that ``x_i = R_i y_i (+ b_i)`` for every field
sharing the layout. Its numeric parameters (lambda, kappa_lambda, ...) are returned by
:meth:`Regularizer.params` and travel to the kernel as an ndarray argument, so sweeping them
never recompiles; only its *structure* (form, prior, Gamma) is compile-time.

Subclasses implement ``@ti.func operator(self, i, M, H0, H0inv, p, aux_in, aux_out) ->
(R, lam, singular)``; ``aux_in``/``aux_out`` are per-particle (N, n, n) state arrays that only
stateful policies (Kalman) read or write.

Shared options (their Hydra keys are the same):

* ``gamma``: ``identity`` or ``frobenius`` (``Gamma_F = diag(1, 1, 1/2)``, rotation-consistent
  prior for the factor-2 mixed unknowns, docs/regularizers.md §1.3);
* ``prior``: ``zero`` (x_bar = 0, the paper) or ``operator`` (x_bar = H0^-1 y, docs/regularizers.md §4.4).
"""

import numpy as np
import taichi as ti

from taichi_sph2.linalg.dense import gauss_jordan, sym_eig
from taichi_sph2.operators.flags import SINGULAR_TOL


class Regularizer:
    """Base class. ``name`` is the config/API name; ``affine`` regularizers add ``b_i``."""

    name = "base"
    affine = False
    #: data-driven regularizers choose lambda per field from the per-neighbour system
    #: (``solve_data``); the solve operator R_i is then unused for x
    data_driven = False
    #: hybrid data-driven regularizers use their layout solve operator R_i where lam_i > 0
    hybrid = False
    #: pooled data-driven regularizers choose lambda over all particles (``pool``), after the
    #: kernel has exported the per-neighbour statistics
    pooled = False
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


GAMMAS = ("identity", "frobenius")
PRIORS = ("zero", "operator")


class RidgeFamily(Regularizer):
    """Shared Tikhonov machinery (docs/regularizers.md §1.2):
    ``x = (H^T H + lam Gamma)^-1 (H^T y + lam Gamma x_bar)`` with ``x_bar = P y``, i.e.
    ``R = (H^T H + lam Gamma)^-1 (H^T + lam Gamma P)``, ``P = 0`` or ``H0^-1``.
    It is linear in y for both priors (the pressure solve needs that, docs/isph.md §4.2)."""

    def __init__(self, dim: int, gamma: str = "identity", prior: str = "zero"):
        super().__init__(dim)
        if gamma not in GAMMAS:
            raise ValueError(f"regularizer.gamma={gamma!r} is not one of {GAMMAS}")
        if prior not in PRIORS:
            raise ValueError(f"regularizer.prior={prior!r} is not one of {PRIORS}")
        self.gamma = gamma
        self.prior = prior
        from taichi_sph2.operators.monomials import frobenius_weight

        self.gamma_diag = tuple(
            float(g) for g in (frobenius_weight(dim) if gamma == "frobenius" else [1.0] * self.n)
        )

    def static_key(self) -> tuple:
        return super().static_key() + (self.gamma, self.prior)

    @ti.func
    def _gamma(self):
        return ti.Matrix([[self.gamma_diag[r] if r == c else 0.0 for c in ti.static(range(self.n))]
                          for r in ti.static(range(self.n))])

    @ti.func
    def tikhonov(self, M, lam, H0inv):
        Gam = self._gamma()
        A = M.transpose() @ M + lam * Gam
        B = M.transpose()
        if ti.static(self.prior == "operator"):
            B += lam * Gam @ H0inv
        R, rel = gauss_jordan(A, B)
        singular = 0
        if not (rel > SINGULAR_TOL):
            R = H0inv
            singular = 1
        return R, singular


def check_options(name: str, options: dict, allowed: tuple[str, ...]) -> None:
    unknown = sorted(set(options) - set(allowed))
    if unknown:
        raise ValueError(
            f"regularizer {name!r} got unknown option(s) {unknown}; allowed: {sorted(allowed)}"
        )


class DataDriven(Regularizer):
    """Base of the per-field, data-driven regularizers (evidence, GCV): they choose lambda from
    the over-determined per-neighbour system in ``solve_data``. Being nonlinear in y, they are
    replaced inside the pressure solve by the service's linear substitute (docs/regularizers.md §1.4)."""

    data_driven = True

    @ti.func
    def operator(self, i, M, H0, H0inv, p: ti.template(), aux_in: ti.template(), aux_out: ti.template()):
        R, singular = self.direct(M, H0inv)
        return R, 0.0, singular

    @ti.func
    def spectrum(self, PtP, Ptt):
        """``(l, V, z)``: eigen-decomposition ``Phi^T Phi = V diag(l) V^T`` (l clipped at 0)
        and ``z = V^T Phi^T t``."""
        ell, Vm = sym_eig(PtP)
        z = Vm.transpose() @ Ptt
        for k in ti.static(range(self.n)):
            ell[k] = ti.max(ell[k], 0.0)
        return ell, Vm, z
