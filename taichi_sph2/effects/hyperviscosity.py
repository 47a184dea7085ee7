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

The solve: conjugate gradients on the matrix-free product (one fused Taichi launch,
:meth:`~taichi_sph2.operators.stencils.PairStencil.biharmonic`: ``L^q`` is never formed), for
the correction ``u** - u*`` (started from ``u*``), to ``||r|| <= rtol ||V u*||`` (``rtol``
1e-8 of the velocity itself: the correction is ~1e-5 of ``u*``, so it is solved to ~1e-3 of
itself, and ``u**`` to 1e-8). The tolerance was chosen by its effect on the velocity, not on
``||V u*||``: on the quick start (N = 1600, to t = 1 s) 1e-8 instead of 1e-10 moved ``u`` at
1 s by 2.3e-7 of max ``|u|`` and ERR u by 1e-6 of itself, and took 7.9 iterations a step
instead of 11.4; 1e-7 moved ``u`` by 1.1e-5 and ERR ∇v by 0.3 % (BENCHMARKS.md §25).
Wall particles keep ``u*`` (their rows are not solved; their
values enter the fluid rows as known). The preconditioner (``preconditioner``): ``factor``
(default), a sparse factorisation of an earlier step's order-4 matrix ``Q = V + s L^T V L``
kept by the rule of :class:`~taichi_sph2.linalg.factor.ReusedFactor` (docs/isph.md §4.8), with
``s = dt nu`` for the order-4 form (``Q`` is its matrix) and ``s = sqrt(dt nu8)`` for the order-8
one, preconditioned by the nested ``Q V^-1 Q = V + 2 s L^T V L + s^2 L^T V L V^-1 L^T V L``,
which equals the system's matrix up to the middle term (``<=`` the system, by ``2 a b <= a^2 +
b^2``, where ``L`` is V-self-adjoint): its condition number stays near 2 however stiff the
system grows (as ``dx^-8`` for a fixed ``nu8``); ``jacobi``, the diagonal. On a disordered
layout ``L`` is not V-self-adjoint and a fresh nested factor needs 7-10 iterations, so the
rule that refactors when the iterations double never fires; ``refactor_cost`` (default 20
iterations, about what a new factor costs at N = 1600: 27 ms against 1.5-2 ms an iteration)
refactors once the iterations beyond the fresh factor's, summed, reach it (late in the quick
start every 20-30 steps instead of 50: 8.2 iterations a step instead of 9.6). Measured on the
dynamic Taylor-Green run at N = 1600, t = 0.3 s: Jacobi 73 iterations, the nested factor of the
same step 7, of a layout 150 steps older 24; at N = 40 000 on the lattice Jacobi needs 1076.

A solve that does not converge in ``maxiter`` iterations (default 2000) is tried once more
with a fresh f64 factor of the step's own matrix, for at most ``RETRY_MAXITER`` (200)
iterations (``hv_iterations`` counts both; a reused or single-precision factor can stall CG on
the step where a moment matrix turns nearly singular: seen once, the dynamic run at dx = 0.1 at
t = 0.72 s, max kappa(M) 8000). One that still does not converge is a numerical breakdown
(:class:`~taichi_sph2.flags.NumericalBreakdown`: the run ends ``diverged``, naming it). It
happens where the full inverse of a nearly singular ``M_i`` makes ``L`` stiff beyond
what the nested factor captures (``L`` is then far from V-self-adjoint): the dynamic
Taylor-Green run with ``regularizer=none`` at t = 1.22 s (max kappa(M) 5200, 657 then 2000
iterations a step, 11 s a step), where ``regularizer=adaptive`` needs 11-17 to t = 2 s.
"""

import numpy as np

from taichi_sph2.effects.base import Effect
from taichi_sph2.flags import NumericalBreakdown
from taichi_sph2.linalg.cg import jacobi_cg

#: the CG preconditioners (module docstring)
PRECONDITIONERS = ("factor", "jacobi")
#: the iterations the retry with a fresh factor may take (module docstring): a fresh nested
#: factor of the step's own matrix converges in 1-20 on the layouts of every sound run; where
#: it needs more, the system itself has gone stiff (the full inverse of a nearly singular M_i:
#: 500 and more at t = 1.2 s of the quick start's scene run on), and the run would crawl
RETRY_MAXITER = 200


class Hyperviscosity(Effect):
    name = "hyperviscosity"
    reads = ("u_star", "layout")
    writes = ("u_star",)
    records = ("hv_iterations", "hv_converged", "hv_energy_ratio")
    needs_operators = True

    def __init__(self, nu4: float | None = None, nu8: float | None = None, rtol: float = 1e-8,
                 maxiter: int = 2000, preconditioner: str = "factor",
                 refactor_iterations: int = 12, refactor_every: int = 50,
                 factor_backend: str = "auto", refactor_cost: float | None = 20.0,
                 factor_precision: str = "f32"):
        from taichi_sph2.linalg.factor import ReusedFactor, check_options

        if nu4 is not None and nu8 is not None:
            raise ValueError(f"give nu4 (order 4) or nu8 (order 8), not "
                             f"both (got nu4={nu4}, nu8={nu8})")
        if nu8 is None:
            nu, key, self.power = (2e-5 if nu4 is None else nu4), "nu4", 1
        else:
            nu, key, self.power = nu8, "nu8", 2
        if not nu > 0:
            raise ValueError(f"{key}={nu} must be > 0 [m^{4 * self.power}/s]")
        if not 0 < rtol < 1 or maxiter < 1:
            raise ValueError(f"need 0 < rtol < 1 (got {rtol}) and "
                             f"maxiter >= 1 (got {maxiter})")
        if preconditioner not in PRECONDITIONERS:
            raise ValueError(f"preconditioner={preconditioner!r} is not one "
                             f"of {list(PRECONDITIONERS)}")
        check_options(factor_backend, factor_precision, refactor_cost,
                      keys={"backend": "factor_backend", "precision": "factor_precision"})
        for name, v in (("refactor_iterations", refactor_iterations),
                        ("refactor_every", refactor_every)):
            if isinstance(v, bool) or int(v) != v or v < 1:
                raise ValueError(f"{name}={v} must be an integer >= 1")
        self.nu, self.rtol, self.maxiter = float(nu), float(rtol), int(maxiter)
        self.preconditioner = preconditioner
        self.factor = (ReusedFactor(int(refactor_iterations), int(refactor_every), factor_backend,
                                     refactor_cost, factor_precision)
                        if preconditioner == "factor" else None)
        if self.factor is not None:
            self.records = self.records + ("hv_refactored",)

    @property
    def order(self) -> int:
        """The derivative order of the dissipation: 4 (``nu4``) or 8 (``nu8``)."""
        return 4 * self.power

    @staticmethod
    def laplacian(stencils):
        """The step's SPH(2) Laplacian as a SciPy CSR matrix (rows sum to zero; ``stencils``:
        the layout's :class:`~taichi_sph2.operators.stencils.LayoutStencils`)."""
        return stencils.laplacian_stencil().csr(0)

    def operator(self, stencils):
        """``L^q``: the Laplacian (order 4) or its square (order 8, a two-ring stencil)."""
        L = self.laplacian(stencils)
        return L if self.power == 1 else (L @ L).tocsr()

    #: the preconditioner's factor, so that a restart repeats the solves
    persistent = ("factor",)

    def apply(self, state, ctx):
        us = state["u_star"]
        V = state["V"]
        c = ctx.dt * self.nu
        fluid = state["kind"] == 0
        out, its, ok = self.solve(ctx.stencils.laplacian_stencil(), V, us, c, fluid)
        if not ok:   # a run that goes on crawls at maxiter iterations a step (module docstring)
            raise NumericalBreakdown(
                f"hyperviscosity: CG did not reach rtol={self.rtol:g} in {its} iterations (with "
                "a fresh factor of the step's matrix for the last of them, where it has one): the "
                "layout's Laplacian has become too ill-conditioned for the implicit smoothing "
                "(the full inverse of a nearly singular M_i); a regularizer (regularizer="
                "adaptive) bounds it")
        e0 = float((V[:, None] * us * us).sum())
        us[:] = out
        e1 = float((V[:, None] * us * us).sum())
        ctx.records.update(hv_iterations=its, hv_converged=ok,
                           hv_energy_ratio=e1 / e0 if e0 > 0 else 1.0)
        if self.factor is not None:
            ctx.records["hv_refactored"] = int(self.factor.refactored)

    def solve(self, L, V, u, c, fluid):
        """``(u**, iterations, converged)``: ``(V + c (L^q)^T V L^q) u** = V u`` on the
        ``fluid`` rows, the others kept (``L`` the step's Laplacian stencil, ``u`` (N, K)): the
        correction ``u** - u`` of every component at once (:func:`~taichi_sph2.linalg.cg.pcg_columns`),
        to ``||r_k|| <= rtol ||V u_k - c K (u_k off the fluid rows)||``, the system's own right-hand
        side for ``u**``."""
        import scipy.sparse as sp

        from taichi_sph2.linalg.cg import pcg_columns

        N, q = len(V), self.power
        u = np.ascontiguousarray(u, dtype=np.float64)
        out = u.copy()
        f = np.flatnonzero(fluid)
        walls = len(f) < N
        Vc = V[:, None]

        def system(X):            # (V + c K) X for full (N, K) blocks
            return L.biharmonic(X, V, c, q)

        xm = np.zeros(u.shape)   # the correction on every row: zero off the fluid ones

        def matvec(D):
            if not walls:
                return system(D)
            xm[f] = D
            return system(xm)[f]

        if self.factor is None:
            diag = self._jacobi(L, V, c, f)[:, None]
            precond = lambda R: R / diag  # noqa: E731
        else:
            def assemble():
                Lf = L.csr(0)[:, f]
                s = c if q == 1 else np.sqrt(c)
                return (sp.diags(V[f]) + s * (Lf.T @ sp.diags(V) @ Lf)).tocsr()

            Vf = V[f][:, None]

            def nested(solve):   # Q^-1 (order 4) or (Q V^-1 Q)^-1 = Q^-1 V Q^-1 (order 8)
                def qsolve(R):
                    return np.asarray(solve(np.asfortranarray(R)), dtype=np.float64)

                return qsolve if q == 1 else (lambda R: qsolve(Vf * qsolve(R)))

            precond = nested(self.factor.preconditioner(len(f), assemble))
        full = system(u)                       # (V + c K) u*
        b_d = (Vc * u - full)[f]               # the correction's right-hand side, -c K u*
        if walls:   # the system's right-hand side for u** on the fluid rows: V u* - c K u*_walls
            x = np.where(fluid[:, None], 0.0, u)
            b = (Vc * u)[f] - (system(x) - Vc * x)[f]
        else:
            b = Vc * u
        atol = self.rtol * np.sqrt(np.einsum("ik,ik->k", b, b))
        d, its, ok = pcg_columns(matvec, b_d, precond, maxiter=self.maxiter, atol=atol)
        last = its
        if not ok and self.factor is not None:
            # a reused (or single-precision) factor can stall CG on the step where an M_i turns
            # nearly singular: once, a fresh f64 factor of this step's own matrix, so that a
            # breakdown means the system, not a stale preconditioner
            precond = nested(self.factor.refresh(assemble, "f64"))
            d, last, ok = pcg_columns(matvec, b_d, precond, atol=atol,
                                      maxiter=min(self.maxiter, RETRY_MAXITER))
            its += last
        out[f] = u[f] + d
        if self.factor is not None:
            self.factor.report(last)
        return out, its, ok

    def _jacobi(self, L, V, c, f):
        """The system's diagonal on the fluid rows (the Jacobi preconditioner)."""
        if self.power == 1:
            return L.biharmonic_diagonal(V, c)[f]
        LL = L.csr(0) @ L.csr(0)
        LLf = LL[:, f]
        return V[f] + c * np.asarray(LLf.multiply(LLf).T @ V).ravel()


def smooth(L, V, u, c, fluid=None, rtol=1e-10, maxiter=2000):
    """``(u**, iterations, converged)``: ``(V + c L^T V L) u** = V u`` on the ``fluid`` rows,
    the other rows kept (``u`` (N, K); ``c = dt nu``; ``L`` the effect's ``L^q`` assembled, a
    SciPy matrix): the assembled Jacobi-CG, the reference of the effect's matrix-free solve."""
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
