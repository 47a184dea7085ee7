"""``pressure_projection``: the pressure Poisson equation on the SPH(2) Laplacian
(docs/isph.md §4):

    <lap p^{n+1}>_(2),i = rho / dt <div u*>_(2),i        (gamma_r = 0 for the periodic TG)

``<lap p>_i = sum_j a_ij (p_j - p_i)`` is applied matrix-free; the system is non-symmetric on
disordered sets, so it is solved by Jacobi-preconditioned BiCGSTAB (tolerance and iteration
limit from config). Periodic null space: the left null vector of a non-symmetric K is not the
constant, so instead of subtracting the mean of the right-hand side one particle is pinned
(``p_pin = 0``; row replaced by the identity) and the mean is removed afterwards. The
convergence of every solve is recorded (iterations, residual, converged). With wall particles
(docs/walls.md §2) their rows set ``p_w`` to the Shepard average of the fluid pressure around
them (right-hand side 0); the border and the mean use the fluid particles only.
"""

import numpy as np
import taichi as ti

from taichi_sph2.effects import register
from taichi_sph2.effects.base import Effect
from taichi_sph2.effects.wall_velocity import shepard
from taichi_sph2.linalg.bicgstab import bicgstab
from taichi_sph2.operators.sph2 import GEOMETRY, LAYOUT, layout_pack


@ti.data_oriented
class PressureKernels:
    """The matrix-free pressure Poisson operator on one engine's bundles (docs/isph.md §4.2)."""

    def __init__(self, engine):
        self.eng = engine
        n, d = engine.n, engine.dim
        self.Acc = ti.types.struct(T=ti.types.matrix(n, d, ti.f64), z=ti.types.vector(n, ti.f64),
                                   diag=ti.f64)

    @ti.func
    def _classical(self, geo: ti.template(), acc: ti.template(), lay: ti.template(),
                   out: ti.template(), i, k, j, r):
        a = 2.0 * self.eng.vol(geo, i, j) * lay.wf[i, k]  # r . grad w_ij / |r_ij|^2
        out[i, k] = a
        acc.diag -= a

    @ti.func
    def _sph2(self, geo: ti.template(), acc: ti.template(), lay: ti.template(),
              out: ti.template(), i, k, j, r):
        gwt = self.eng._vec3(lay.gwt, i, k)
        omega = self.eng._omega(geo, i, j, r, gwt)
        a = acc.z.dot(2.0 * (omega * self.eng._s(r) - self.eng.vol(geo, i, j) * (acc.T @ gwt)))
        out[i, k] = a
        acc.diag -= a

    @ti.kernel
    def laplacian_coefficients(self, kind: ti.template(), geo: GEOMETRY, lay: LAYOUT,
                               a_out: ti.types.ndarray(), diag_out: ti.types.ndarray()):
        """Pair coefficients of ``<lap p>_i = sum_j a_ij (p_j - p_i)``; ``diag_i = -sum_j a_ij``
        (``lay.R``: the solve operator to use, which the caller may substitute).

        * ``kind = "sph2"``: ``a_ij = (R_i^T c) . b_ij``, ``b_ij = 2 (omega_ij s_ij - V_j T_i grad~w_ij)``
          (docs/isph.md §4.2), the SPH(2) Laplacian with the regularized solve operator;
        * ``kind = "classical"``: ``a_ij = 2 V_j r_ij . grad w_ij / r_ij^2`` (docs/operators.md §6.4), always >= 0
          (an M-matrix), not consistent on disorder.
        """
        d = ti.static(self.eng.dim)
        n = ti.static(self.eng.n)
        for i in range(geo.x.shape[0]):
            c = self.eng.trace_selector(geo, i)  # physical trace in i's frame
            acc = self.Acc(T=self.eng._mat(lay.T, i, n, d), z=self.eng._mat(lay.R, i, n, n).transpose() @ c,
                           diag=0.0)
            if ti.static(kind == "classical"):
                self.eng.each_neighbour(geo, i, self._classical, acc, lay, a_out)
            else:
                self.eng.each_neighbour(geo, i, self._sph2, acc, lay, a_out)
            for k in range(self.eng.n_neighbours(geo, i), geo.nbr.shape[1]):
                a_out[i, k] = 0.0
            diag_out[i] = acc.diag

    @ti.kernel
    def apply_laplacian(self, geo: GEOMETRY, a_in: ti.types.ndarray(), p: ti.types.ndarray(),
                        pin: ti.i32, out: ti.types.ndarray()):
        """``out_i = sum_j a_ij (p_j - p_i)``; row ``pin`` (if >= 0) is replaced by ``p_pin``."""
        for i in range(p.shape[0]):
            acc = 0.0
            for k in range(self.eng.n_neighbours(geo, i)):
                acc += a_in[i, k] * (p[geo.nbr[i, k]] - p[i])
            out[i] = acc
            if i == pin:
                out[i] = p[i]


_kernels: dict = {}


def pressure_kernels(engine) -> PressureKernels:
    """One compiled set per engine (engines are cached per runtime, dimension and kernel)."""
    if id(engine) not in _kernels or _kernels[id(engine)][0] is not engine:
        _kernels[id(engine)] = (engine, PressureKernels(engine))
    return _kernels[id(engine)][1]


class PressureMatrix:
    """``(a_ij, diag_i)`` of ``<lap p>_i = sum_j a_ij (p_j - p_i)`` for the operator service's
    current layout, rebuilt when the layout changes (``ops.n_layouts``). One per service
    (:func:`pressure_matrix`), so that the effects of a step that need the same coefficients
    (the PPE, the hyperviscosity) compute them once.

    ``clip_negative`` drops negative off-diagonal coefficients (an M-matrix again; rows still
    sum to zero), giving up consistency where the SPH(2) stencil lost positivity."""

    def __init__(self, ops):
        self.ops = ops
        self.kernels = pressure_kernels(ops.engine)
        self._layout_key = None
        self._by_options = {}   # (clip_negative, kind) -> (a, diag) of the current layout
        self._a = self._diag = None
        self.n_computed = 0     # coefficient sets computed (tests count the shared work)

    def coefficients(self, clip_negative: bool = False, kind: str = "sph2"):
        ops = self.ops
        key = (id(ops.layout), ops.n_layouts)
        if self._layout_key != key:
            self._layout_key, self._by_options = key, {}
        opts = (bool(clip_negative), kind)
        if opts not in self._by_options:
            N = len(ops.x)
            a = np.zeros((N, ops.nl.capacity))
            diag = np.zeros(N)
            R = ops.linear_solve_operator() if kind == "sph2" else ops.layout["R"]
            self.kernels.laplacian_coefficients(kind, ops.geo, layout_pack(ops.layout, R=R), a, diag)
            if clip_negative:
                a = np.maximum(a, 0.0)
                diag = -a.sum(axis=1)
            self._by_options[opts] = (a, diag)
            self.n_computed += 1
        self._a, self._diag = self._by_options[opts]
        return self._a, self._diag

    def apply(self, p, pin=-1, a=None):
        """``sum_j a_ij (p_j - p_i)`` with the coefficients last asked for, or with ``a`` (the
        same neighbour lists, other rows: the walls', or another option set's)."""
        out = np.zeros_like(p)
        self.kernels.apply_laplacian(self.ops.geo, self._a if a is None else a,
                                     np.ascontiguousarray(p), int(pin), out)
        return out


def pressure_matrix(ops) -> PressureMatrix:
    """The operator service's one :class:`PressureMatrix` (kept in ``ops.shared``)."""
    m = ops.shared.get("pressure_matrix")
    if m is None:
        m = ops.shared["pressure_matrix"] = PressureMatrix(ops)
    return m


WARM_STARTS = ("extrapolate", "previous", "none")
SOLVERS = ("bicgstab", "amg")


@register
class PressureProjection(Effect):
    name = "pressure_projection"
    reads = ("u_star", "layout")
    writes = ("p", "div_u_star")
    records = ("ppe_iterations", "ppe_residual", "ppe_converged", "ppe_negative_coefficients")
    needs_operators = True

    def __init__(self, rho: float = 1.0, rtol: float = 1e-8, maxiter: int = 500, pin: int = 0,
                 warm_start: str = "extrapolate", divergence: str = "sph2", null_space: str = "lagrange",
                 atol: float = 1e-9, clip_negative: bool = False, laplacian: str = "sph2",
                 solver: str = "bicgstab", amg: str = "rs", amg_rebuild_every: int = 10):
        if solver not in SOLVERS:
            raise ValueError(f"effects.pressure_projection.solver={solver!r} is not one of {SOLVERS}")
        if solver == "amg" and null_space != "lagrange":
            raise ValueError("effects.pressure_projection.solver=amg needs null_space=lagrange")
        if solver == "amg":
            from taichi_sph2.linalg.amg import AMG_KINDS, BorderedAMG

            if amg not in AMG_KINDS:
                raise ValueError(f"effects.pressure_projection.amg={amg!r} is not one of {AMG_KINDS}")
            if int(amg_rebuild_every) < 1:
                raise ValueError("effects.pressure_projection.amg_rebuild_every must be >= 1")
        # AMG-preconditioned GMRES on the assembled matrix (docs/isph.md §4.3), or None
        self._amg = BorderedAMG(amg=amg, rebuild_every=int(amg_rebuild_every)) if solver == "amg" else None
        if laplacian not in ("sph2", "classical"):
            raise ValueError(f"effects.pressure_projection.laplacian={laplacian!r} is not one of ('sph2', 'classical')")
        self.laplacian = laplacian
        self.clip_negative = bool(clip_negative)
        self.atol = float(atol)  # absolute floor on ||r|| (rhs units rho/dt * div)
        if null_space not in ("lagrange", "pin"):
            raise ValueError(f"effects.pressure_projection.null_space={null_space!r} is not one of ('lagrange', 'pin')")
        self.null_space = null_space
        if divergence not in ("sph1", "sph2"):
            raise ValueError(f"effects.pressure_projection.divergence={divergence!r} is not one of ('sph1', 'sph2')")
        self.g = "g2" if divergence == "sph2" else "g1"
        if not (rho > 0 and 0 < rtol < 1 and maxiter >= 1):  # noqa: SIM102
            raise ValueError("effects.pressure_projection: need rho > 0, 0 < rtol < 1, maxiter >= 1")
        self.rho, self.rtol, self.maxiter, self.pin = float(rho), float(rtol), int(maxiter), int(pin)
        if warm_start not in WARM_STARTS:
            raise ValueError(f"effects.pressure_projection.warm_start={warm_start!r} is not one of {WARM_STARTS}")
        self.warm_start = warm_start
        self._p_prev = None  # p^{n-1}, for the linear extrapolation of the initial guess
        self._walls = None  # (layout key, a, diag) with the wall rows (scenes with walls only)

    def permute(self, perm):
        if self._p_prev is not None:
            self._p_prev = self._p_prev[perm]
        if self._amg is not None:  # the hierarchy belongs to the old particle order
            self._amg.invalidate()

    def checkpoint(self):
        """p^{n-1} of the warm start; the pressure matrix is rebuilt from the layout."""
        return {} if self._p_prev is None else {"p_prev": self._p_prev}

    def restore(self, saved):
        self._p_prev = saved["p_prev"].copy() if "p_prev" in saved else None

    def apply(self, state, ctx):
        ops = ctx.ops
        us = state["u_star"]
        out = ops.apply(us, group="u_star")
        div = np.einsum("ikk->i", out[self.g])  # sum_a [<grad u*_a>(2)]_a
        state["div_u_star"][:] = div
        rhs = self.rho / ctx.dt * div
        matrix = pressure_matrix(ops)
        a, diag = matrix.coefficients(self.clip_negative, self.laplacian)
        fluid = None if np.all(state["kind"] == 0) else state["kind"] == 0
        if fluid is not None:  # wall rows: p_w = Shepard average of the fluid p, rhs 0
            a, diag = self._wall_rows(ops, state["kind"], a, diag, fluid)
            rhs[~fluid] = 0.0
        lap = lambda p, pin=-1: matrix.apply(p, pin, a)  # noqa: E731
        ctx.records["ppe_negative_coefficients"] = int(np.count_nonzero(a < 0.0))
        d = diag.copy()
        d[np.abs(d) < 1e-300] = 1.0
        guess = self._initial_guess(state["p"])
        if self.null_space == "pin":
            rhs[self.pin] = 0.0
            d[self.pin] = 1.0

            def matvec(p):
                return lap(p, pin=self.pin)

            x0 = None if guess is None else guess - guess[self.pin]
            precond = lambda r: r / d  # noqa: E731
        else:
            V = state["V"] if fluid is None else state["V"] * fluid  # border: fluid only
            # balances the border row with K's rows
            scale = float(np.mean(np.abs(diag if fluid is None else diag[fluid])))
            w = V / V.sum() * scale
            n = len(rhs)
            col = 1.0 if fluid is None else fluid.astype(float)  # the border column

            def matvec(z):
                out = np.empty_like(z)
                out[:n] = lap(z[:n]) + z[n] * col
                out[n] = w @ z[:n]
                return out

            rhs = np.append(rhs, 0.0)
            x0 = None if guess is None else np.append(guess - _mean(guess, fluid), 0.0)
            dd = np.append(d, scale)
            precond = lambda r: r / dd  # noqa: E731
        if self._amg is not None:
            p_, mu, info = self._amg.solve(a, diag, ops.nl.nbr, ops.nl.count, w, rhs[:n],
                                           step=ctx.step, x0=x0,
                                           col=None if fluid is None else col, rtol=self.rtol,
                                           atol=self.atol, maxiter=self.maxiter)
            z = np.append(p_, mu)
        else:
            z, info = bicgstab(matvec, rhs, x0=x0, precond=precond, rtol=self.rtol,
                               maxiter=self.maxiter, atol=self.atol)
        p = z[: len(state["p"])]
        self._p_prev = state["p"].copy()
        state["p"][:] = p - _mean(p, fluid)
        ctx.records.update(ppe_iterations=info.iterations, ppe_residual=info.residual,
                           ppe_converged=info.converged)

    def _wall_rows(self, ops, kind, a, diag, fluid):
        """``(a, diag)`` with every wall particle's row replaced by ``s (sum_f W_wf p_f - p_w)``
        (Adami et al. 2012 eq. 27 without body force: a Neumann-type extrapolation of the
        fluid pressure, docs/walls.md §2), ``s`` the mean |diag| of the fluid rows; once per
        layout. Rows still sum to zero, so the constant stays the null space."""
        key = (id(ops.layout), ops.n_layouts, self.clip_negative, self.laplacian)
        if self._walls is None or self._walls[0] != key:
            sh = shepard(ops, kind)
            scale = float(np.mean(np.abs(diag[fluid])))
            a, diag = a.copy(), diag.copy()
            a[sh.walls] = 0.0
            a[sh.walls, : sh.W.shape[1]] = scale * sh.W
            diag[sh.walls] = -scale
            self._walls = (key, a, diag)
        return self._walls[1], self._walls[2]

    def _initial_guess(self, p_n):
        """Krylov initial guess: ``2 p^n - p^{n-1}`` (``extrapolate``, default: pressure is
        smooth in time, so this removes the O(dt) part of the initial residual), ``p^n``
        (``previous``) or zero (``none``). Values are per particle (Lagrangian)."""
        if self.warm_start == "none":
            return None
        if self.warm_start == "extrapolate" and self._p_prev is not None:
            return 2.0 * p_n - self._p_prev
        return p_n


def _mean(v, fluid):
    """The mean over all particles, or over the fluid ones where there are walls."""
    return v.mean() if fluid is None else v[fluid].mean()
