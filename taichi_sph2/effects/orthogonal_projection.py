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

The solve (``solver``): ``cg`` (default), conjugate gradients on the matrix-free product
``(S + eps I) psi`` (one fused Taichi launch, :meth:`~taichi_sph2.operators.stencils.PairStencil.schur`:
``S`` is never formed), started from the previous step's ``psi``, to ``||r|| <= rtol ||D u*||``
(``rtol`` 1e-10: it differs from the direct solve by 2e-11 to 2e-9 of max ``|psi|``); ``direct``,
the sparse LU of SciPy (SuperLU) on the assembled ``S + eps I``. The CG preconditioner
(``preconditioner``): ``factor`` (default), a sparse factorisation of an earlier step's ``S + eps
I`` (:class:`~taichi_sph2.linalg.factor.ReusedFactor`, docs/isph.md §4.8), replaced when a solve
needs more than ``refactor_iterations`` (default 12) iterations or the factor is ``refactor_every``
(default 50) solves old; ``jacobi``, the diagonal. ``S + eps I`` has a condition number ~ max eig
/ eps ~ 1e4 on the lattice and its near-null modes couple into the right-hand side as the layout
disorders: with the Jacobi preconditioner CG needed 14 iterations at t = 0 of the dynamic
Taylor-Green run and 220-300 after 0.3 s; with the factor of a step a few steps old, 4-16.
Algebraic multigrid (pyamg, smoothed aggregation or Ruge-Stuben) as the preconditioner was slower
than Jacobi (61-125 CG iterations): the shifted near-null modes are checkerboards, not the smooth
modes AMG coarsens (BENCHMARKS.md §13.1).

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

from taichi_sph2.effects.base import Effect
from taichi_sph2.linalg.cg import pcg

#: the solves of ``(S + eps I) psi = D u*`` (module docstring)
SOLVERS = ("cg", "direct")
#: CG's preconditioners (module docstring)
PRECONDITIONERS = ("factor", "jacobi")
#: the divergences it can keep zero (module docstring)
DIVERGENCES = ("sph2", "gmls")


def project(D, V, us, shift, solve):
    """The V-orthogonal projection of ``us`` onto ``ker D`` for the divergence ``D`` (a
    :class:`~taichi_sph2.operators.stencils.PairStencil` or
    :class:`~taichi_sph2.operators.stencils.MatrixDivergence`; module docstring):
    ``(S + eps I) psi = D u*``, ``S = D V^-1 D^T``, ``eps = shift * mean(diag S)``,
    ``P u* = u* - V^-1 D^T psi``. ``solve(D, inv_V, eps, rhs, diag)`` returns ``(psi,
    iterations, converged)`` (``diag`` the diagonal of ``S + eps I``). Returns ``(P u*, V^-1 D^T
    psi, psi, D u*, records)``."""
    inv_V = 1.0 / np.asarray(V, dtype=np.float64)
    div = D.apply_div(us)
    dS = D.schur_diagonal(inv_V)
    eps = shift * float(dS.mean() or 1.0)
    psi, its, converged = solve(D, inv_V, eps, div, dS + eps)
    corr = D.apply_T(psi) * inv_V[:, None]
    u = us - corr
    after = D.apply_div(u)
    res = float(np.linalg.norm(D.schur(psi, inv_V, eps) - div) / max(np.linalg.norm(div), 1e-300))
    return u, corr, psi, div, {"ppe_residual": res, "div_u_after": float(np.abs(after).max()),
                               "ppe_iterations": its, "ppe_converged": converged}


class OrthogonalProjection(Effect):
    name = "orthogonal_projection"
    supports_free_surface = False  # no Dirichlet rows (docs/free_surface.md §3)
    reads = ("u_star", "layout")
    writes = ("u", "p", "div_u_star", "grad_p")
    records = ("ppe_iterations", "ppe_residual", "ppe_converged", "div_u_after")
    needs_operators = True
    needs_correction = False  # it writes u itself
    supports_walls = False

    def __init__(self, rho: float = 1.0, shift: float = 1e-3, solver: str = "cg",
                 rtol: float = 1e-10, maxiter: int = 5000, divergence: str = "sph2",
                 gmls_order: int = 4, gmls_support: float = 1.5,
                 gmls_neighbours_min: float = 2.0,
                 preconditioner: str = "factor", refactor_iterations: int = 12,
                 refactor_every: int = 50, factor_backend: str = "auto",
                 refactor_cost: float | None = None, factor_precision: str = "f32"):
        from taichi_sph2.linalg.factor import ReusedFactor, check_options
        from taichi_sph2.operators.gmls import MAX_ORDER

        if not rho > 0:
            raise ValueError(f"rho={rho} must be > 0")
        if not 0 <= shift < 1:
            raise ValueError(f"shift={shift} must be in [0, 1)")
        if solver not in SOLVERS:
            raise ValueError(f"solver={solver!r} is not one of {list(SOLVERS)}")
        if not 0 < rtol < 1 or maxiter < 1:
            raise ValueError(f"need 0 < rtol < 1 (got {rtol}) and maxiter >= 1 (got "
                             f"{maxiter})")
        if divergence not in DIVERGENCES:
            raise ValueError(f"divergence={divergence!r} is not one of {list(DIVERGENCES)}")
        if (isinstance(gmls_order, bool) or int(gmls_order) != gmls_order
                or not 1 <= gmls_order <= MAX_ORDER):
            raise ValueError(f"gmls_order={gmls_order} must be an integer in 1..{MAX_ORDER}")
        if not (np.isfinite(gmls_support) and gmls_support >= 1.0):
            raise ValueError(f"gmls_support={gmls_support} must be finite and >= 1 (a "
                             "multiple of the SPH(2) support)")
        if not (np.isfinite(gmls_neighbours_min) and gmls_neighbours_min >= 0.0):
            raise ValueError(f"gmls_neighbours_min={gmls_neighbours_min} must be finite and >= 0 "
                             "(the fewest neighbours of a GMLS support, in fit unknowns; 0: "
                             "never enlarge one)")
        if preconditioner not in PRECONDITIONERS:
            raise ValueError(f"preconditioner={preconditioner!r} is not one of "
                             f"{list(PRECONDITIONERS)}")
        check_options(factor_backend, factor_precision, refactor_cost,
                      keys={"backend": "factor_backend", "precision": "factor_precision"})
        for name, v in (("refactor_iterations", refactor_iterations),
                        ("refactor_every", refactor_every)):
            if isinstance(v, bool) or int(v) != v or v < 1:
                raise ValueError(f"{name}={v} must be an integer >= 1")
        self.rho, self.shift, self.solver = float(rho), float(shift), solver
        self.rtol, self.maxiter = float(rtol), int(maxiter)
        self.divergence, self.gmls_order = divergence, int(gmls_order)
        self.gmls_support = float(gmls_support)
        self.gmls_neighbours_min = float(gmls_neighbours_min)
        self.preconditioner = preconditioner
        if divergence == "gmls":
            self.records = self.records + ("gmls_cond_max", "gmls_neighbours_min",
                                           "gmls_capped", "gmls_grown")
        self.factor = None
        if solver == "cg" and preconditioner == "factor":
            self.factor = ReusedFactor(int(refactor_iterations), int(refactor_every),
                                        factor_backend, refactor_cost, factor_precision)
            self.records = self.records + ("ppe_refactored",)
        self.psi = None  # the previous step's multiplier: CG's initial guess
        self._gmls_buffers = {}  # the fit's arrays, written again each step

    #: the previous multiplier (CG's initial guess) and the preconditioner's factor, so a
    #: restart repeats the solve
    persistent = ("psi", "factor")

    def _solve(self, D, inv_V, eps, div, diag):
        """``(psi, iterations, converged)`` of ``(S + eps I) psi = div`` (``diag`` its
        diagonal)."""
        if self.solver == "direct":
            import scipy.sparse as sp
            import scipy.sparse.linalg as spla

            Sr = (D.schur_matrix(inv_V) + eps * sp.identity(len(div))).tocsc()
            return spla.spsolve(Sr, div), 1, True
        x0 = self.psi if self.psi is not None and len(self.psi) == len(div) else None
        if self.factor is None:
            precond = lambda r: r / diag  # noqa: E731
        else:
            import scipy.sparse as sp

            from taichi_sph2.linalg.factor import as_precond

            precond = as_precond(self.factor.preconditioner(
                len(div), lambda: D.schur_matrix(inv_V) + eps * sp.identity(len(div))))
        out = np.empty(len(div))
        psi, its, ok = pcg(lambda p: D.schur(p, inv_V, eps, out=out), div, precond, x0=x0,
                           rtol=self.rtol, maxiter=self.maxiter)
        if self.factor is not None:
            self.factor.report(its)
        return psi, its, ok

    def setup(self, state, ctx):
        if (state["kind"] != 0).any():
            raise ValueError("scheme/projection=orthogonal: wall particles are not supported yet "
                             "(use scheme/projection=approximate)")
        self.shapes = {"u": (state.dim,), "grad_p": (state.dim,)}
        super().setup(state, ctx)
        if self.divergence == "gmls":   # the service builds the GMLS lists with its own
            ctx.request_outer_lists(self.gmls_scale, self.gmls_min_count(state.dim))

    def gmls_min_count(self, dim: int) -> int:
        """The fewest neighbours a GMLS support may hold before it is enlarged:
        ``gmls_neighbours_min`` times the fit's unknowns (``2 x 14 = 28`` at order 4 in 2D; the
        lattice support of 1.5 times the SPH(2) radius holds 36, docs/operators.md §10)."""
        from taichi_sph2.operators.gmls import n_monomials

        return int(np.ceil(self.gmls_neighbours_min * n_monomials(dim, self.gmls_order)))

    def gmls_scale(self, builder, B, grow=None):
        """``s_i``: each particle's GMLS support over its SPH(2) one, ``gmls_support`` times
        ``grow`` (1, or more for a particle beside a void of the layout whose support held
        fewer than :meth:`gmls_min_count` neighbours: the builder enlarges it step by step,
        :meth:`~taichi_sph2.operators.layout.LayoutBuilder.outer_lists`), capped so that its
        longest half-axis (support radius / sigma_min(B_i) times s_i) stays below half the
        shortest periodic length (beyond it a neighbour has two images in the support). The
        GMLS frame is ``B_i / s_i``, so ``|B_i r| < s_i R`` is ``|(B_i / s_i) r| < R``."""
        N = len(B)
        s_i = np.full(N, self.gmls_support)
        if grow is not None:
            s_i = s_i * grow
        periodic = [L for L, p in zip(builder.domain.length, builder.domain.periodic) if p]
        if periodic:
            smin = np.linalg.svd(B, compute_uv=False)[:, -1]
            s_i = np.minimum(s_i, 0.99 * (min(periodic) / 2.0) * smin
                             / builder.support_radius)
        return s_i

    def divergence_stencil(self, ctx, diagnostics=True, reuse=False):
        """The step's divergence as a :class:`~taichi_sph2.operators.stencils.PairStencil`
        (``D u = sum_a D_a u_a``), and the records of its construction (``diagnostics``:
        kappa of the GMLS moment matrices, on metrics steps; ``reuse``: the fit writes into the
        effect's buffers of the last step, whose stencil is done with). ``ctx``: what gives
        the layout, its stencils and the larger supports' lists (a
        :class:`~taichi_sph2.effects.base.StepContext`)."""
        if self.divergence == "sph2":
            return ctx.stencils.gradient(), {}
        from taichi_sph2.operators.gmls import gmls_fit

        lay = ctx.layout
        lists, frames, s_i = ctx.outer_lists(self.gmls_scale, self.gmls_min_count(lay.dim))
        D, info = gmls_fit(lay.x, lay.V, lists, lay.domain, frames, lay.h, self.gmls_order,
                           lay.kernel, diagnostics=diagnostics,
                           buffers=self._gmls_buffers if reuse else None)
        return D, {"gmls_cond_max": info["cond_max"],
                   "gmls_neighbours_min": info["neighbours_min"],
                   "gmls_capped": int(np.count_nonzero(s_i < self.gmls_support)),
                   "gmls_grown": int(np.count_nonzero(s_i > self.gmls_support))}

    def divergence_matrices(self, ctx):
        """``[D_x, D_y(, D_z)]`` (CSR) of the step's layout and the records of their
        construction (studies and tests)."""
        D, info = self.divergence_stencil(ctx)
        return [D.csr(a) for a in range(D.K)], info

    def _project(self, ctx, V, us):
        """``(P u*, V^-1 D^T psi, psi, D u*)`` for the step's layout."""
        D, made = self.divergence_stencil(ctx, diagnostics=ctx.is_sample_step, reuse=True)
        ctx.records.update(made)
        u, corr, psi, div, info = project(D, V, us, self.shift, self._solve)
        self.psi = psi
        ctx.records.update(info)
        if self.factor is not None:
            ctx.records["ppe_refactored"] = int(self.factor.refactored)
        return u, corr, psi, div

    def apply(self, state, ctx):
        u, corr, psi, div = self._project(ctx, state["V"], state["u_star"])
        state["div_u_star"][:] = div
        state["u"][:] = u
        p = -self.rho / ctx.dt * psi / state["V"]
        state["p"][:] = p - p.mean()
        state["grad_p"][:] = corr * (self.rho / ctx.dt)
