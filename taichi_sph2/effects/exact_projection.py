"""``exact_projection``: the pressure Poisson equation on the step's own divergence of its
own gradient, ``K = D G`` (docs/isph.md §4.6; "exact" projection, Cummins & Rudman 1999,
J. Comput. Phys. 152:584):

    D G p^{n+1} + mu = rho / dt D u*,     u^{n+1} = u* - dt / rho G p^{n+1}

with ``G`` the SPH(2) gradient the pressure correction applies (the run's regularizer and
support frames) and ``D`` the divergence built from it. Then ``P = I - G (DG)^+ D`` is a
projection (``P^2 = P``, eigenvalues 0 and 1): no velocity mode is amplified from one step to
the next, whatever the layout, where the approximate projection's ``rho(P)`` exceeds 1 on a
disordered layout (docs/diagnostics.md). ``D G`` has a two-ring stencil; it is assembled as a
sparse matrix from the per-pair gradient coefficients and solved directly (SciPy's SuperLU)
with a Lagrange border (the uniform ``mu``, a zero-mean ``p``) for the periodic null space.
On a disordered layout a uniform part of ``D u*`` is not in the range of ``D G`` (``1^T D !=
0``): ``mu`` takes it, so ``D u^{n+1} = dt/rho mu`` is uniform rather than zero. The effect writes ``p``; ``pressure_correction`` applies it.
With a stateful regularizer (Kalman) the correction's gradient is affine (its prior offset):
``G`` here is its linear part, so the projection is exact up to that offset's gradient.
"""

import numpy as np
import taichi as ti

from taichi_sph2.effects import register
from taichi_sph2.effects.base import Effect
from taichi_sph2.operators.sph2 import GEOMETRY, LAYOUT, layout_pack


@ti.data_oriented
class GradientKernels:
    """Per-pair coefficients of the SPH(2) gradient, ``<grad phi>_i = sum_j c_ij (phi_j - phi_i)``."""

    def __init__(self, engine):
        self.eng = engine
        n, d = engine.n, engine.dim
        self.Acc = ti.types.struct(T=ti.types.matrix(n, d, ti.f64), GR=ti.types.matrix(d, n, ti.f64),
                                   B=ti.types.matrix(d, d, ti.f64))

    @ti.func
    def _pair(self, geo: ti.template(), acc: ti.template(), lay: ti.template(),
              out: ti.template(), i, k, j, r):
        # g1 = sum V_j grad~w phi_ij;  y = sum b_ij phi_ij, b_ij = 2 (omega s - V_j T grad~w);
        # g2 = g1 - 1/2 G^T R y  =>  c_ij = V_j grad~w - 1/2 G^T R b_ij (then B^T c in a frame)
        gwt = self.eng._vec3(lay.gwt, i, k)
        Vj = self.eng.vol(geo, i, j)
        b = 2.0 * (self.eng._omega(geo, i, j, r, gwt) * self.eng._s(r) - Vj * (acc.T @ gwt))
        c = acc.B @ (Vj * gwt - 0.5 * (acc.GR @ b))
        for a in ti.static(range(self.eng.dim)):
            out[i, k, a] = c[a]

    @ti.kernel
    def coefficients(self, geo: GEOMETRY, lay: LAYOUT, c_out: ti.types.ndarray()):
        d = ti.static(self.eng.dim)
        n = ti.static(self.eng.n)
        for i in range(geo.x.shape[0]):
            Bt = ti.Matrix.identity(ti.f64, d)
            if ti.static(self.eng.framed):
                Bt = self.eng.frame(geo, i).transpose()
            acc = self.Acc(T=self.eng._mat(lay.T, i, n, d),
                           GR=self.eng._mat(lay.G, i, n, d).transpose() @ self.eng._mat(lay.R, i, n, n),
                           B=Bt)
            self.eng.each_neighbour(geo, i, self._pair, acc, lay, c_out)


_kernels: dict = {}


def gradient_kernels(engine) -> GradientKernels:
    if id(engine) not in _kernels or _kernels[id(engine)][0] is not engine:
        _kernels[id(engine)] = (engine, GradientKernels(engine))
    return _kernels[id(engine)][1]


def sparse_gradient(ops):
    """``[G_x, G_y(, G_z)]`` as SciPy CSR matrices (N x N) of the current layout:
    ``(G_a phi)_i = sum_j c_ij,a (phi_j - phi_i)``, assembled like the PPE matrix."""
    from taichi_sph2.linalg.amg import pressure_csr

    N, d = ops.x.shape
    c = np.zeros((N, ops.nl.capacity, d))   # zero past each particle's neighbour count
    gradient_kernels(ops.engine).coefficients(ops.geo, layout_pack(ops.layout), c)
    return [pressure_csr(c[:, :, a], -c[:, :, a].sum(axis=1), ops.nl.nbr, ops.nl.count)
            for a in range(d)]


@register
class ExactProjection(Effect):
    name = "exact_projection"
    reads = ("u_star", "layout")
    writes = ("p", "div_u_star")
    records = ("ppe_iterations", "ppe_residual", "ppe_converged", "div_u_uniform")
    needs_operators = True

    def __init__(self, rho: float = 1.0):
        if not rho > 0:
            raise ValueError(f"effects.exact_projection.rho={rho} must be > 0")
        self.rho = float(rho)

    def apply(self, state, ctx):
        import scipy.sparse as sp
        import scipy.sparse.linalg as spla

        ops = ctx.ops
        Gs = sparse_gradient(ops)
        us = state["u_star"]
        div = sum(Ga @ us[:, a] for a, Ga in enumerate(Gs))
        state["div_u_star"][:] = div
        V = state["V"]
        rhs = self.rho / ctx.dt * div
        K = sum(Ga @ Ga for Ga in Gs).tocsr()
        N = len(rhs)
        w = (V / V.sum())[None, :]
        scale = float(abs(K.diagonal()).mean()) or 1.0
        A = sp.bmat([[K, sp.csr_matrix(np.full((N, 1), scale))], [sp.csr_matrix(w * scale), None]],
                    format="csc")
        z = spla.spsolve(A, np.append(rhs, 0.0))
        p, mu = z[:N], z[N] * scale
        # K p + mu 1 = rhs: the part of rhs outside range(K) is the uniform mu, and
        # D u^{n+1} = D u* - dt/rho K p = dt/rho mu
        res = float(np.linalg.norm(K @ p + mu - rhs) / max(np.linalg.norm(rhs), 1e-300))
        state["p"][:] = p - p.mean()
        ctx.records.update(ppe_iterations=1, ppe_residual=res, ppe_converged=bool(res < 1e-8),
                           div_u_uniform=ctx.dt / self.rho * mu)
