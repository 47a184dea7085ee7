"""``hyperviscosity``: a fourth-order numerical dissipation of the predictor (docs/isph.md §3.1),
one implicit Euler step of the gradient flow of ``nu4/2 ||L u||_V^2``:

    (V + dt nu4 L^T V L) u** = V u*          (each velocity component; V = diag(V_i))

``L`` is the step's SPH(2) Laplacian as a sparse matrix (``<lap u>_i = sum_j a_ij (u_j -
u_i)``, the per-pair coefficients of the pressure Poisson matrix, docs/isph.md §4.2; with a
stateful regularizer, the substitute linear one's). ``u**`` replaces ``u*`` before the
projection. Properties, on every layout:

* **dissipative**: ``A = V^-1 L^T V L`` is self-adjoint and positive semi-definite in the
  V-inner product, so ``||u**||_V <= ||u*||_V`` (the kinetic energy never rises) when every
  row is solved; kept wall rows (a moving lid) may pass their energy on, as viscosity does;
* **unconditionally stable**: implicit, whatever ``dt nu4`` and the support. The explicit
  ``u* - dt nu4 L L u*`` is neither: it blew up with the stretched ellipses of
  ``support.max_stretch=4`` or ``13`` (t = 0.41 s), and with a per-particle coefficient its
  kinetic energy rose 2.8 % above the exact one, since ``L L`` is not dissipative on a
  disordered layout (docs/results_dynamic_support.md §4.2);
* **linear fields pass unchanged** (``L u = 0`` for them, the SPH(2) Laplacian being exact
  for quadratics), and a smooth field is damped at the rate of ``nu4 grad^4``: on a lattice
  ``L^T V L = V grad^4`` to the Laplacian's truncation error, so a Fourier mode ``k`` keeps
  ``1 / (1 + dt nu4 |k|^4)`` of its amplitude per step.

So it damps what varies on the scale of a few particle spacings much more than the flow:
for the Taylor-Green mode (``|k|^2 = 2 pi^2``) ``nu4 = 2e-5 m^4/s`` is a decay rate of
``nu4 |k|^4 = 0.0078 /s``, 40 % of the physical ``nu |k|^2 = 0.020 /s``, and a plane wave of
wavelength ``4 dx = 0.2 m`` (``k = 31 /m``) at 19 /s. Hyperviscosity as the stabilizer of
meshless operators on scattered nodes: Fornberg & Lehto 2011, J. Comput. Phys. 230:2270 (there added
explicitly as ``gamma Delta^k``; here in the symmetric, implicit form that keeps it
dissipative with a non-symmetric ``L``).

The solve: conjugate gradients (SciPy), matrix-free (two sparse products per iteration), with
the Jacobi preconditioner ``V_j + dt nu4 sum_i V_i L_ij^2``, from ``u*``, to ``||r|| <= rtol
||V u*||``. Wall particles keep ``u*`` (their rows are not solved; their values enter the fluid
rows as known).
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

    def __init__(self, nu4: float = 2e-5, rtol: float = 1e-10, maxiter: int = 2000):
        if not nu4 > 0:
            raise ValueError(f"effects.hyperviscosity.nu4={nu4} must be > 0 [m^4/s]")
        if not 0 < rtol < 1 or maxiter < 1:
            raise ValueError(f"effects.hyperviscosity: need 0 < rtol < 1 (got {rtol}) and "
                             f"maxiter >= 1 (got {maxiter})")
        self.nu4, self.rtol, self.maxiter = float(nu4), float(rtol), int(maxiter)

    def laplacian(self, ops):
        """The step's SPH(2) Laplacian as a SciPy CSR matrix (rows sum to zero)."""
        from taichi_sph2.linalg.amg import pressure_csr

        a, diag = ops.pressure_matrix().coefficients()   # shared with the PPE's, if any
        return pressure_csr(a, diag, ops.nl.nbr, ops.nl.count)

    def apply(self, state, ctx):
        us = state["u_star"]
        V = state["V"]
        out, its, ok = smooth(self.laplacian(ctx.ops), V, us, ctx.dt * self.nu4,
                              fluid=state["kind"] == 0, rtol=self.rtol, maxiter=self.maxiter)
        e0 = float((V[:, None] * us * us).sum())
        us[:] = out
        e1 = float((V[:, None] * us * us).sum())
        ctx.records.update(hv_iterations=its, hv_converged=ok,
                           hv_energy_ratio=e1 / e0 if e0 > 0 else 1.0)


def smooth(L, V, u, c, fluid=None, rtol=1e-10, maxiter=2000):
    """``(u**, iterations, converged)``: ``(V + c L^T V L) u** = V u`` on the ``fluid`` rows,
    the other rows kept (``u`` (N, K); ``c = dt nu4``)."""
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
