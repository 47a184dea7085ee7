"""``orthogonal_projection``: the step's velocity is the field nearest to ``u*`` in the
particles' volume-weighted norm that the SPH(2) divergence calls divergence-free
(docs/isph.md §4.7):

    u^{n+1} = argmin_u  sum_i V_i |u_i - u*_i|^2   subject to   D u = 0,

with ``D`` the step's SPH(2) divergence (exact for quadratic fields on any layout, with the
run's regularizer and support frames). Its solution is

    (S + eps I) psi = D u*,   S = D V^-1 D^T,      u^{n+1} = u* - V^-1 D^T psi,

``psi`` the Lagrange multiplier of the constraint (not the paper's regularization
parameter ``lam_i``).

With ``eps = 0``, ``P = I - V^-1 D^T S^+ D`` is the V-orthogonal projection onto ``ker D``:
idempotent and non-expansive (``||P u||_V <= ||u||_V``) on every layout, which neither the
approximate projection (not a projection: its spectral radius passes 1 on a stretched layout)
nor the exact one (a projection, but oblique) is. The gradient it applies is the negative
adjoint of ``D``, ``G* = -V^-1 D^T V``: the SPH(2) gradient on a lattice, inconsistent on a
disordered layout. (The discrete Hodge projection in its least-squares form; the adjoint pair
on particles: Cummins & Rudman 1999, J. Comput. Phys. 152:584.)

``S`` is symmetric positive semi-definite. On a near-lattice layout it has near-null modes
(the checkerboards of the lattice, exactly null there) whose share of ``D u*`` the exact
pseudo-inverse amplifies by ``1/sigma``; a sparse direct solve of the singular system returns
garbage in them (measured on the Taylor-Green run: the kinetic energy falls 16 % within 10
steps with a shift of 1e-12, 15 % within 90 steps with 1e-6). The shift
``eps = shift * mean(diag S)`` (default 1e-3) leaves them out: on the 40 x 40 lattice
``eps = 61``, the size of the smallest non-zero (checkerboard) eigenvalue, 1.6 % of the
Rayleigh quotient 3910 of the smoothest physical mode ``sin(pi x)``; ``P`` keeps
its eigenvalues in [0, 1] (non-expansive) and is idempotent up to the shift. Measured
(docs/results_dynamic_support.md §2-3): with the paper's support less accurate than the
approximate projection (the exact velocity is divergence-free only to ``D``'s truncation
error, and forcing ``D u = 0`` exactly moves it by that error over ``sigma_min(D)``); with
``support=deformation`` the run stays ok to t = 2 s and is twice as accurate at 0.5 s, but its
error still passes 5 % at 0.73 s.

The solve (``solver``): ``cg`` (default), conjugate gradients (SciPy) with the Jacobi
preconditioner, started from the previous step's ``psi``, to ``||r|| <= rtol ||D u*||``
(``rtol`` 1e-10: it differs from the direct solve by 2e-11 to 2e-9 of max ``|psi|``); ``direct``, the
sparse LU of SciPy (SuperLU). ``S + eps I`` is symmetric positive definite with condition
number ~ max eig / eps ~ 1e4, so CG needs ~``sqrt(1e4)`` iterations, each one sparse matvec.
Measured on the run's own systems with ``support=deformation`` (69-184 non-zeros per row,
from a zero guess; benchmarks/orthogonal_solve.py, BENCHMARKS.md §13.1): N = 1600, 18-46 ms
against 144-219 ms for SuperLU; N = 6400, 87-154 ms against 2.9 s. Algebraic multigrid
(pyamg, smoothed aggregation or Ruge-Stuben) as the preconditioner was slower than Jacobi
(61-125 CG iterations, 91-483 ms with its setup): the shifted near-null modes are
checkerboards, not the smooth modes AMG coarsens.

The divergence (``divergence``): ``sph2`` (default), the SPH(2) divergence above, on the
operators' own neighbour lists; ``gmls``, the trace of a GMLS gradient exact for polynomials of
degree ``gmls_order`` (default 4) on a support ``gmls_support`` (default 1.5) times the SPH(2)
one, in the same per-particle frames (:mod:`taichi_sph2.operators.gmls`, docs/operators.md
§10), each capped so that its longest half-axis stays below half the periodic box (records
``gmls_capped``, ``gmls_cond_max``, ``gmls_neighbours_min``). The projection is the same
V-orthogonal one for either, so non-expansive on every layout; only which fields count as
divergence-free changes. On the stretched layouts of the dynamic Taylor-Green run the GMLS
divergence holds the exact flow 7x closer than SPH(2)'s at t = 1 s, and the run's ERR u there
is 0.053 instead of 0.071 (docs/results_dynamic_support.md §4.4).

The pressure it writes is ``p = -rho/dt V^-1 psi`` (zero mean), so that
``u^{n+1} = u* - dt/rho G* p``, and ``grad_p = G* p``. This effect replaces both
``pressure_projection`` and ``pressure_correction``; periodic scenes only (no wall rows).
"""

import numpy as np

from taichi_sph2.effects import register
from taichi_sph2.effects.base import Effect
from taichi_sph2.effects.exact_projection import sparse_gradient
from taichi_sph2.linalg.cg import jacobi_cg

#: the solves of ``(S + eps I) psi = D u*`` (module docstring)
SOLVERS = ("cg", "direct")
#: the divergences it can keep zero (module docstring)
DIVERGENCES = ("sph2", "gmls")


def project(Ds, V, us, shift, solve):
    """The V-orthogonal projection of ``us`` onto ``ker D`` for the divergence ``D u = sum_a
    Ds[a] u_a`` (module docstring): ``(S + eps I) psi = D u*``, ``S = D V^-1 D^T``,
    ``eps = shift * mean(diag S)``, ``P u* = u* - V^-1 D^T psi``. ``solve(Sr, rhs)`` returns
    ``(psi, iterations, converged)``. Returns ``(P u*, V^-1 D^T psi, psi, D u*, records)``."""
    import scipy.sparse as sp

    div = sum(Da @ us[:, a] for a, Da in enumerate(Ds))
    DT = [Da.T.tocsr() for Da in Ds]
    S = sum(Da @ sp.diags(1.0 / V) @ DaT for Da, DaT in zip(Ds, DT))
    eps = shift * float(S.diagonal().mean() or 1.0)
    Sr = (S + eps * sp.identity(S.shape[0])).tocsr()
    psi, its, converged = solve(Sr, div)
    corr = np.stack([(DaT @ psi) / V for DaT in DT], axis=1)
    u = us - corr
    after = sum(Da @ u[:, a] for a, Da in enumerate(Ds))
    res = float(np.linalg.norm(Sr @ psi - div) / max(np.linalg.norm(div), 1e-300))
    return u, corr, psi, div, {"ppe_residual": res, "div_u_after": float(np.abs(after).max()),
                               "ppe_iterations": its, "ppe_converged": converged}


@register
class OrthogonalProjection(Effect):
    name = "orthogonal_projection"
    reads = ("u_star", "layout")
    writes = ("u", "p", "div_u_star", "grad_p")
    records = ("ppe_iterations", "ppe_residual", "ppe_converged", "div_u_after")
    needs_operators = True

    def __init__(self, rho: float = 1.0, shift: float = 1e-3, solver: str = "cg",
                 rtol: float = 1e-10, maxiter: int = 5000, divergence: str = "sph2",
                 gmls_order: int = 4, gmls_support: float = 1.5):
        from taichi_sph2.operators.gmls import MAX_ORDER

        if not rho > 0:
            raise ValueError(f"effects.orthogonal_projection.rho={rho} must be > 0")
        if not 0 <= shift < 1:
            raise ValueError(f"effects.orthogonal_projection.shift={shift} must be in [0, 1)")
        if solver not in SOLVERS:
            raise ValueError(f"effects.orthogonal_projection.solver={solver!r} is not one of "
                             f"{list(SOLVERS)}")
        if not 0 < rtol < 1 or maxiter < 1:
            raise ValueError(f"effects.orthogonal_projection: need 0 < rtol < 1 (got {rtol}) and "
                             f"maxiter >= 1 (got {maxiter})")
        if divergence not in DIVERGENCES:
            raise ValueError(f"effects.orthogonal_projection.divergence={divergence!r} is not one "
                             f"of {list(DIVERGENCES)}")
        if (isinstance(gmls_order, bool) or int(gmls_order) != gmls_order
                or not 1 <= gmls_order <= MAX_ORDER):
            raise ValueError(f"effects.orthogonal_projection.gmls_order={gmls_order} must be an "
                             f"integer in 1..{MAX_ORDER}")
        if not (np.isfinite(gmls_support) and gmls_support >= 1.0):
            raise ValueError(f"effects.orthogonal_projection.gmls_support={gmls_support} must be "
                             "finite and >= 1 (a multiple of the SPH(2) support)")
        self.rho, self.shift, self.solver = float(rho), float(shift), solver
        self.rtol, self.maxiter = float(rtol), int(maxiter)
        self.divergence, self.gmls_order = divergence, int(gmls_order)
        self.gmls_support = float(gmls_support)
        if divergence == "gmls":
            self.records = self.records + ("gmls_cond_max", "gmls_neighbours_min",
                                           "gmls_capped")
        self._gmls_capacity = None  # the GMLS lists' capacity, grown as the cell list grows it
        self._psi = None  # the previous step's multiplier: CG's initial guess

    def permute(self, perm):
        if self._psi is not None:
            self._psi = self._psi[perm]

    def checkpoint(self):
        """The previous multiplier (CG's initial guess), so a restart repeats the solve."""
        return {} if self._psi is None else {"psi": self._psi}

    def restore(self, saved):
        self._psi = saved["psi"].copy() if "psi" in saved else None

    def _solve(self, Sr, div):
        """``(psi, iterations, converged)`` of ``Sr psi = div``."""
        import scipy.sparse.linalg as spla

        if self.solver == "direct":
            return spla.spsolve(Sr.tocsc(), div), 1, True
        x0 = self._psi if self._psi is not None and len(self._psi) == len(div) else None
        return jacobi_cg(Sr, div, Sr.diagonal(), x0=x0, rtol=self.rtol, maxiter=self.maxiter)

    def setup(self, state, ctx):
        if (state["kind"] != 0).any():
            raise ValueError("projection=orthogonal: wall particles are not supported yet "
                             "(use projection=approximate)")
        self.shapes = {"u": (state.dim,), "grad_p": (state.dim,)}
        super().setup(state, ctx)

    def divergence_matrices(self, ops):
        """``[D_x, D_y(, D_z)]`` (CSR) of the step's layout, ``D u = sum_a D_a u_a``, and the
        records of their construction."""
        if self.divergence == "sph2":
            return sparse_gradient(ops), {}
        from taichi_sph2.operators.gmls import gmls_gradient

        kernel = ops.engine.kernel
        N, d = ops.x.shape
        B = ops.frames if ops.frames is not None else np.broadcast_to(np.eye(d), (N, d, d))
        # each particle's support is gmls_support times its SPH(2) ellipse, but its longest
        # half-axis (support radius / sigma_min(B_i) times s_i) stays below half the shortest
        # periodic length (beyond it a neighbour has two images in the support); folded into
        # the frame B_i / s_i, so that |B_i r| < s_i R is the cell list's |(B_i / s_i) r| < R
        s_i = np.full(N, self.gmls_support)
        periodic = [L for L, p in zip(ops.domain.length, ops.domain.periodic) if p]
        if periodic:
            smin = np.linalg.svd(B, compute_uv=False)[:, -1]
            s_i = np.minimum(s_i, 0.99 * (min(periodic) / 2.0) * smin
                             / kernel.support_radius(ops.h))
        frames = B / s_i[:, None, None]
        cap = self._gmls_capacity or int(ops.nl.capacity * self.gmls_support ** d) + 8
        nl = ops.cells.build(ops.x, kernel.support_radius(ops.h), ops.domain, cap,
                             on_overflow="grow", frames=frames)
        self._gmls_capacity = max(cap, nl.max_count + nl.max_count // 4 + 1)
        Ds, info = gmls_gradient(ops.x, ops.V, nl.nbr, nl.count, ops.domain, frames, ops.h,
                                 self.gmls_order, kernel.f_np, kernel.support_factor)
        return Ds, {"gmls_cond_max": info["cond_max"],
                    "gmls_neighbours_min": info["neighbours_min"],
                    "gmls_capped": int(np.count_nonzero(s_i < self.gmls_support))}

    def _project(self, ctx, V, us):
        """``(P u*, V^-1 D^T psi, psi, D u*)`` for the step's layout."""
        Ds, made = self.divergence_matrices(ctx.ops)
        ctx.records.update(made)
        u, corr, psi, div, info = project(Ds, V, us, self.shift, self._solve)
        self._psi = psi
        ctx.records.update(info)
        return u, corr, psi, div

    def apply(self, state, ctx):
        u, corr, psi, div = self._project(ctx, state["V"], state["u_star"])
        state["div_u_star"][:] = div
        state["u"][:] = u
        p = -self.rho / ctx.dt * psi / state["V"]
        state["p"][:] = p - p.mean()
        state["grad_p"][:] = corr * (self.rho / ctx.dt)

