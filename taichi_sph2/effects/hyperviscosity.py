"""``hyperviscosity``: a fourth- or eighth-order numerical dissipation of the predictor
(docs/isph.md §3.1), one implicit Euler step of the gradient flow of ``nu/2 ||L^q u||_V^2``:

    (V + dt nu (L^q)^T V L^q) u** = V u*      (each velocity component; V = diag(V_i))

with ``q = 1`` (``nu4``, the order-4 form ``nu4 grad^4``) or ``q = 2`` (``nu8``, the order-8
form ``nu8 grad^8``). ``L`` is the step's SPH(2) Laplacian as a sparse matrix (``<lap u>_i =
sum_j a_ij (u_j - u_i)``, the per-pair coefficients of the pressure Poisson matrix,
docs/isph.md §4.2; with a stateful regularizer, the substitute linear one's). ``u**`` replaces
``u*`` before the projection. Properties, on every layout:

* **dissipative**: ``A = V^-1 (L^q)^T V L^q`` is self-adjoint and positive semi-definite in the
  V-inner product, so ``||u**||_V <= ||u*||_V`` (the kinetic energy never rises) when every
  row is solved; kept wall rows (a moving lid) may pass their energy on, as viscosity does;
* **unconditionally stable**: implicit, whatever ``dt nu`` and the support. The explicit
  ``u* - dt nu4 L L u*`` is neither: it blew up with the stretched ellipses of
  ``support.max_stretch=4`` or ``13`` (t = 0.41 s), and with a per-particle coefficient its
  kinetic energy rose 2.8 % above the exact one, since ``L L`` is not dissipative on a
  disordered layout (docs/results_dynamic_support.md §4.2);
* **polynomials pass unchanged**: linear fields for ``q = 1`` (``L u = 0``, the SPH(2)
  Laplacian being exact for quadratics), quadratics too for ``q = 2`` (``L u`` is then a
  constant, which ``L`` maps to zero: its rows sum to zero), on any layout, with the
  unregularized full inverse; a ridge (``fixed``, ``adaptive``) makes ``L`` inexact for
  quadratics, and so both statements hold only to the ridge's bias;
* a smooth field is damped at the rate of ``nu4 |k|^4`` or ``nu8 |k|^8``: on a lattice
  ``(L^q)^T V L^q = V grad^(4q)`` to the Laplacian's truncation error, so a Fourier mode ``k``
  keeps ``1 / (1 + dt nu |k|^(4q))`` of its amplitude per step.

So it damps what varies on the scale of a few particle spacings much more than the flow:
for the Taylor-Green mode (``|k|^2 = 2 pi^2``) ``nu4 = 2e-5 m^4/s`` is a decay rate of
``nu4 |k|^4 = 0.0078 /s``, 40 % of the physical ``nu |k|^2 = 0.020 /s``, and a plane wave of
wavelength ``4 dx = 0.2 m`` (``k = 31 /m``) at 19 /s. The order-8 form is more selective: its
default ``nu8 = 2.2e-10 m^8/s`` damps the 0.2 m wave 11x faster (210 /s) and the Taylor-Green
mode at ``nu8 |k|^8 = 3.3e-5 /s``, 230x slower; it carries the dynamic run's error at 1 s from
0.053 to 0.033 (docs/results_dynamic_support.md §4.5). Hyperviscosity ``gamma Delta^k`` as the
stabilizer of meshless operators on scattered nodes, its power chosen with the stencil:
Fornberg & Lehto 2011, J. Comput. Phys. 230:2270 (there added explicitly; here in the
symmetric, implicit form that keeps it dissipative with a non-symmetric ``L``).

The solve: conjugate gradients (SciPy), matrix-free (two sparse products per iteration with
``L^q`` assembled once per step), with the Jacobi preconditioner ``V_j + dt nu sum_i V_i
(L^q)_ij^2``, from ``u*``, to ``||r|| <= rtol ||V u*||``. Wall particles keep ``u*`` (their rows
are not solved; their values enter the fluid rows as known). The order-8 system is stiffer:
about 90 CG iterations per step at 0.8 s of the dynamic run against 7 for order 4.
"""

import numpy as np

from taichi_sph2.effects import register
from taichi_sph2.effects.base import Effect
from taichi_sph2.linalg.cg import jacobi_cg


@register
class Hyperviscosity(Effect):
    name = "hyperviscosity"
    reads = ("u_star", "layout")
    writes = ("u_star",)
    records = ("hv_iterations", "hv_converged", "hv_energy_ratio")
    needs_operators = True

    def __init__(self, nu4: float | None = None, nu8: float | None = None, rtol: float = 1e-10,
                 maxiter: int = 2000):
        if nu4 is not None and nu8 is not None:
            raise ValueError(f"effects.hyperviscosity: give nu4 (order 4) or nu8 (order 8), not "
                             f"both (got nu4={nu4}, nu8={nu8})")
        if nu8 is None:
            nu, key, self.power = (2e-5 if nu4 is None else nu4), "nu4", 1
        else:
            nu, key, self.power = nu8, "nu8", 2
        if not nu > 0:
            raise ValueError(f"effects.hyperviscosity.{key}={nu} must be > 0 [m^{4 * self.power}/s]")
        if not 0 < rtol < 1 or maxiter < 1:
            raise ValueError(f"effects.hyperviscosity: need 0 < rtol < 1 (got {rtol}) and "
                             f"maxiter >= 1 (got {maxiter})")
        self.nu, self.rtol, self.maxiter = float(nu), float(rtol), int(maxiter)

    @property
    def order(self) -> int:
        """The derivative order of the dissipation: 4 (``nu4``) or 8 (``nu8``)."""
        return 4 * self.power

    def laplacian(self, ops):
        """The step's SPH(2) Laplacian as a SciPy CSR matrix (rows sum to zero)."""
        from taichi_sph2.linalg.amg import pressure_csr

        a, diag = ops.pressure_matrix().coefficients()   # shared with the PPE's, if any
        return pressure_csr(a, diag, ops.nl.nbr, ops.nl.count)

    def operator(self, ops):
        """``L^q``: the Laplacian (order 4) or its square (order 8, a two-ring stencil)."""
        L = self.laplacian(ops)
        return L if self.power == 1 else (L @ L).tocsr()

    def apply(self, state, ctx):
        us = state["u_star"]
        V = state["V"]
        out, its, ok = smooth(self.operator(ctx.ops), V, us, ctx.dt * self.nu,
                              fluid=state["kind"] == 0, rtol=self.rtol, maxiter=self.maxiter)
        e0 = float((V[:, None] * us * us).sum())
        us[:] = out
        e1 = float((V[:, None] * us * us).sum())
        ctx.records.update(hv_iterations=its, hv_converged=ok,
                           hv_energy_ratio=e1 / e0 if e0 > 0 else 1.0)


def smooth(L, V, u, c, fluid=None, rtol=1e-10, maxiter=2000):
    """``(u**, iterations, converged)``: ``(V + c L^T V L) u** = V u`` on the ``fluid`` rows,
    the other rows kept (``u`` (N, K); ``c = dt nu``; ``L`` the effect's ``L^q``)."""
    import scipy.sparse.linalg as spla

    N = len(V)
    fluid = np.ones(N, dtype=bool) if fluid is None else np.asarray(fluid, dtype=bool)
    u = np.asarray(u, dtype=np.float64)
    out = u.copy()
    Lf = L[:, fluid]               # columns of the unknowns
    fixed = ~fluid
    Vf = V[fluid]
    diag = Vf + c * np.asarray(Lf.multiply(Lf).T @ V).ravel()

    def matvec(x):
        return Vf * x + c * (Lf.T @ (V * (Lf @ x)))

    A = spla.LinearOperator((int(fluid.sum()),) * 2, matvec=matvec, dtype=float)
    its, ok = 0, True
    for k in range(u.shape[1]):
        b = Vf * u[fluid, k]
        if fixed.any():  # the kept rows' values are known: move them to the right-hand side
            b = b - c * (Lf.T @ (V * (L[:, fixed] @ u[fixed, k])))
        x, n, conv = jacobi_cg(A, b, diag, x0=u[fluid, k].copy(), rtol=rtol, maxiter=maxiter)
        out[fluid, k] = x
        its, ok = max(its, n), ok and conv
    return out, its, ok
