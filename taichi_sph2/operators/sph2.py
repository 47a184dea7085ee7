"""The SPH(2) operator engine: Taichi kernels for geometry, the regularized solve and fields.

Equations: see :mod:`taichi_sph2.operators` (docs/operators.md §§4-6). All per-particle
arrays are passed as ndarray arguments (NumPy arrays or ``ti.ndarray``), so one compiled kernel
serves every particle count and every arch; ``h`` and the regularizer's parameters are run-time
arguments, so h/dx and lambda sweeps never recompile. Every sum is a per-particle gather over
the particle's own neighbour list (no atomics), so results are deterministic.

Array shapes (N particles, cap = neighbour capacity, K fields, d dims, n = d(d+1)/2):
``L (N,d,d)``, ``gwt (N,cap,d)`` = corrected kernel gradients per pair, ``G, T (N,n,d)``,
``M, R (N,n,n)``, values ``(N,K)``, ``g1, g2 (N,K,d)``, ``x (N,K,n)``, ``lap* (N,K)``.
"""

import numpy as np
import taichi as ti

from taichi_sph2.linalg.dense import gauss_jordan, singular_value_range
from taichi_sph2.operators import flags as F
from taichi_sph2.operators.monomials import PAIRS, n_unknowns
from taichi_sph2.particles.domain import min_image


@ti.data_oriented
class SPH2Engine:
    """Compiled SPH(2) operators for one dimension and one kernel (regularizer: per call)."""

    def __init__(self, dim: int, kernel):
        self.dim = dim
        self.n = n_unknowns(dim)
        self.kernel = kernel
        self.pairs = PAIRS[dim]

    # -- helpers ---------------------------------------------------------------------------
    @ti.func
    def _vec(self, arr: ti.template(), i):
        return ti.Vector([arr[i, a] for a in ti.static(range(self.dim))])

    @ti.func
    def _rij(self, x: ti.template(), i, j, bx):
        """``r_ij = r_j - r_i`` (minimum image)."""
        return min_image(self._vec(x, j) - self._vec(x, i), bx)

    @ti.func
    def _s(self, r):
        """Quadratic monomials s(r), docs/operators.md §1.3."""
        return ti.Vector([r[ti.static(a)] * r[ti.static(b)] for a, b in ti.static(self.pairs)])

    @ti.func
    def _c(self):
        return ti.Vector([1.0 if a == b else 0.0 for a, b in ti.static(self.pairs)])

    @ti.func
    def _box(self, box: ti.template()):
        return ti.Vector([box[a] for a in ti.static(range(self.dim))])

    @ti.func
    def _grad_w(self, r, h):
        """``grad w_ij = -(dw/dr) r_ij / |r_ij|`` (points from i to j)."""
        rn = r.norm()
        return -self.kernel.dwdr(rn, h) * r / rn

    # -- layout (once per particle configuration) -----------------------------------------
    @ti.kernel
    def geometry(
        self,
        x: ti.types.ndarray(),
        V: ti.types.ndarray(),
        nbr: ti.types.ndarray(),
        count: ti.types.ndarray(),
        box: ti.types.ndarray(),
        h: ti.f64,
        lam_A: ti.f64,
        diagnostics: ti.i32,
        L_out: ti.types.ndarray(),
        gwt_out: ti.types.ndarray(),
        G_out: ti.types.ndarray(),
        T_out: ti.types.ndarray(),
        M_out: ti.types.ndarray(),
        condA_out: ti.types.ndarray(),
        flags_out: ti.types.ndarray(),
    ):
        d = ti.static(self.dim)
        n = ti.static(self.n)
        bx = self._box(box)
        for i in range(x.shape[0]):
            cnt = ti.min(count[i], nbr.shape[1])
            flag = 0
            if cnt < n:
                flag |= F.FEW_NEIGHBORS
            # §4.1 A_i = sum_j V_j grad w_ij (x) r_ij
            A = ti.Matrix.zero(ti.f64, d, d)
            for k in range(cnt):
                j = nbr[i, k]
                r = self._rij(x, i, j, bx)
                A += V[j] * self._grad_w(r, h).outer_product(r)
            L = ti.Matrix.zero(ti.f64, d, d)
            rel = 0.0
            if lam_A > 0.0:  # optional ridge on A (docs/operators.md §4.2): (A^T A + lam_A I)^-1 A^T
                L, rel = gauss_jordan(
                    A.transpose() @ A + lam_A * ti.Matrix.identity(ti.f64, d), A.transpose()
                )
            else:
                L, rel = gauss_jordan(A, ti.Matrix.identity(ti.f64, d))
            if not (rel > F.SINGULAR_TOL):
                L = ti.Matrix.identity(ti.f64, d)  # fallback: uncorrected gradient
                flag |= F.A_SINGULAR
            if diagnostics != 0:  # kappa(A_i): a Jacobi eigensolve, skipped on non-sample steps
                smin, smax = singular_value_range(A)
                condA_out[i] = smax / smin if smin > 0.0 else ti.math.inf
            # §5.1-5.2: G_i, omega_ij, S_i, T_i; M_i = S_i - T_i G_i^T
            G = ti.Matrix.zero(ti.f64, n, d)
            S = ti.Matrix.zero(ti.f64, n, n)
            T = ti.Matrix.zero(ti.f64, n, d)
            for k in range(cnt):
                j = nbr[i, k]
                r = self._rij(x, i, j, bx)
                gwt = L @ self._grad_w(r, h)
                for a in ti.static(range(d)):
                    gwt_out[i, k, a] = gwt[a]
                s = self._s(r)
                G += V[j] * s.outer_product(gwt)
                omega = V[j] * r.dot(gwt) / r.norm_sqr() ** 2
                S += omega * s.outer_product(s)
                T += omega * s.outer_product(r)
            M = S - T @ G.transpose()
            for a, b in ti.static(ti.ndrange(d, d)):
                L_out[i, a, b] = L[a, b]
            for m in ti.static(range(n)):
                for a in ti.static(range(d)):
                    G_out[i, m, a] = G[m, a]
                    T_out[i, m, a] = T[m, a]
                for l in ti.static(range(n)):
                    M_out[i, m, l] = M[m, l]
            flags_out[i] = flag

    @ti.func
    def _mat(self, arr: ti.template(), i, rows: ti.template(), cols: ti.template()):
        return ti.Matrix([[arr[i, r, c] for c in ti.static(range(cols))] for r in ti.static(range(rows))])

    @ti.func
    def _mat2(self, arr: ti.template(), rows: ti.template(), cols: ti.template()):
        return ti.Matrix([[arr[r, c] for c in ti.static(range(cols))] for r in ti.static(range(rows))])

    @ti.kernel
    def solve_operator(
        self,
        reg: ti.template(),
        p: ti.types.ndarray(),
        M_in: ti.types.ndarray(),
        H0_in: ti.types.ndarray(),
        H0inv_in: ti.types.ndarray(),
        R_out: ti.types.ndarray(),
        lam_out: ti.types.ndarray(),
        dH_out: ti.types.ndarray(),
        cond_out: ti.types.ndarray(),
        smin_out: ti.types.ndarray(),
        flags_out: ti.types.ndarray(),
        aux_in: ti.types.ndarray(),
        aux_out: ti.types.ndarray(),
        diagnostics: ti.i32,
    ):
        """``R_i`` from the regularizer policy, plus ``lam_i``, ``||M_i - H0||_F``, kappa(M_i)."""
        n = ti.static(self.n)
        H0 = self._mat2(H0_in, n, n)
        H0inv = self._mat2(H0inv_in, n, n)
        for i in range(M_in.shape[0]):
            M = self._mat(M_in, i, n, n)
            R, lam, singular = reg.operator(i, M, H0, H0inv, p, aux_in, aux_out)
            if singular != 0:
                flags_out[i] |= F.M_SINGULAR
            for m in ti.static(range(n)):
                for l in ti.static(range(n)):
                    R_out[i, m, l] = R[m, l]
            lam_out[i] = lam
            dH_out[i] = (M - H0).norm()
            if diagnostics != 0:
                smin, smax = singular_value_range(M)
                smin_out[i] = smin
                cond_out[i] = smax / smin if smin > 0.0 else ti.math.inf

    # -- fields (per layout, any number of fields) ------------------------------------------
    @ti.kernel
    def fields(
        self,
        reg: ti.template(),
        p: ti.types.ndarray(),
        x: ti.types.ndarray(),
        V: ti.types.ndarray(),
        nbr: ti.types.ndarray(),
        count: ti.types.ndarray(),
        box: ti.types.ndarray(),
        h: ti.f64,
        gwt_in: ti.types.ndarray(),
        G_in: ti.types.ndarray(),
        R_in: ti.types.ndarray(),
        b_in: ti.types.ndarray(),
        phi: ti.types.ndarray(),
        g1_out: ti.types.ndarray(),
        y_out: ti.types.ndarray(),
        x_out: ti.types.ndarray(),
        g2_out: ti.types.ndarray(),
        lap_out: ti.types.ndarray(),
        ni_out: ti.types.ndarray(),
        sum_out: ti.types.ndarray(),
        lamf_out: ti.types.ndarray(),
        lam_in: ti.types.ndarray(),
        stats_out: ti.types.ndarray(),
    ):
        """Per field (docs/operators.md): g1 §4.2, y §5.1, x = R y + b, g2 §6.1, lap = c.x, NI = c.y, SUM.

        Data-driven regularizers (``reg.data_driven``: evidence, GCV) instead receive the
        sufficient statistics of the over-determined per-neighbour system (docs/regularizers.md §1.6):
        ``Phi^T Phi = sum_j omega_ij a_ij a_ij^T``, ``Phi^T t = sum_j omega_ij t_ij a_ij``,
        ``t^T t = sum_j omega_ij t_ij^2`` with ``a_ij = s_ij - G_i r_ij``, ``t_ij = 2 e_ij``.
        Pooled ones (``reg.pooled``) also write them to ``stats_out[i, f]`` as
        ``(Phi^T Phi row-major, Phi^T t, t^T t, N_i)`` and solve nothing here: the caller
        chooses lambda over all particles and fills x, g2 and lap (``stats_out`` is a (1, 1, 1)
        placeholder otherwise).
        """
        d = ti.static(self.dim)
        n = ti.static(self.n)
        bx = self._box(box)
        c = self._c()
        for i in range(x.shape[0]):
            cnt = ti.min(count[i], nbr.shape[1])
            G = self._mat(G_in, i, n, d)
            R = self._mat(R_in, i, n, n)
            for f in range(phi.shape[1]):
                g1 = ti.Vector.zero(ti.f64, d)
                lap_sum = 0.0
                for k in range(cnt):
                    j = nbr[i, k]
                    dphi = phi[j, f] - phi[i, f]
                    g1 += V[j] * dphi * self._vec3(gwt_in, i, k)
                    r = self._rij(x, i, j, bx)
                    # classical SUM Laplacian (uncorrected grad w), docs/operators.md §6.4
                    lap_sum += 2.0 * V[j] * dphi * r.dot(self._grad_w(r, h)) / r.norm_sqr()
                y = ti.Vector.zero(ti.f64, n)
                PtP = ti.Matrix.zero(ti.f64, n, n)
                Ptt = ti.Vector.zero(ti.f64, n)
                tt = 0.0
                for k in range(cnt):
                    j = nbr[i, k]
                    r = self._rij(x, i, j, bx)
                    gwt = self._vec3(gwt_in, i, k)
                    omega = V[j] * r.dot(gwt) / r.norm_sqr() ** 2
                    e = phi[j, f] - phi[i, f] - r.dot(g1)
                    s_ij = self._s(r)
                    y += 2.0 * omega * e * s_ij
                    if ti.static(reg.data_driven):
                        a = s_ij - G @ r
                        PtP += omega * a.outer_product(a)
                        Ptt += omega * 2.0 * e * a
                        tt += omega * 4.0 * e * e
                xs = ti.Vector.zero(ti.f64, n)
                lamf = 0.0
                if ti.static(reg.pooled):  # x and lambda come from the caller's pooled solve
                    for a in ti.static(range(n)):
                        for b in ti.static(range(n)):
                            stats_out[i, f, a * n + b] = PtP[a, b]
                        stats_out[i, f, n * n + a] = Ptt[a]
                    stats_out[i, f, n * n + n] = tt
                    stats_out[i, f, n * n + n + 1] = ti.cast(cnt, ti.f64)
                elif ti.static(reg.data_driven):
                    xs, lamf = reg.solve_data(PtP, Ptt, tt, cnt, p)
                    if ti.static(reg.hybrid):  # ill-conditioned particles: the layout's ridge
                        if lam_in[i] > 0.0:
                            xs = R @ y
                            lamf = lam_in[i]
                else:
                    b = ti.Vector([b_in[i, f, m] for m in ti.static(range(n))])
                    xs = R @ y + b
                lamf_out[i, f] = lamf
                g2 = g1 - 0.5 * (G.transpose() @ xs)
                for a in ti.static(range(d)):
                    g1_out[i, f, a] = g1[a]
                    g2_out[i, f, a] = g2[a]
                for m in ti.static(range(n)):
                    y_out[i, f, m] = y[m]
                    x_out[i, f, m] = xs[m]
                lap_out[i, f] = c.dot(xs)
                ni_out[i, f] = c.dot(y)
                sum_out[i, f] = lap_sum

    # -- the pressure Poisson matrix, matrix-free (docs/isph.md §4.2) -------------------------
    @ti.kernel
    def laplacian_coefficients(
        self,
        kind: ti.template(),
        x: ti.types.ndarray(),
        V: ti.types.ndarray(),
        nbr: ti.types.ndarray(),
        count: ti.types.ndarray(),
        box: ti.types.ndarray(),
        h: ti.f64,
        gwt_in: ti.types.ndarray(),
        T_in: ti.types.ndarray(),
        R_in: ti.types.ndarray(),
        a_out: ti.types.ndarray(),
        diag_out: ti.types.ndarray(),
    ):
        """Pair coefficients of ``<lap p>_i = sum_j a_ij (p_j - p_i)``; ``diag_i = -sum_j a_ij``.

        * ``kind = "sph2"``: ``a_ij = (R_i^T c) . b_ij``, ``b_ij = 2 (omega_ij s_ij - V_j T_i grad~w_ij)``
          (docs/isph.md §4.2), the SPH(2) Laplacian with the regularized solve operator;
        * ``kind = "classical"``: ``a_ij = 2 V_j r_ij . grad w_ij / r_ij^2`` (docs/operators.md §6.4), always >= 0
          (an M-matrix), not consistent on disorder.
        """
        d = ti.static(self.dim)
        n = ti.static(self.n)
        bx = self._box(box)
        c = self._c()
        for i in range(x.shape[0]):
            cnt = ti.min(count[i], nbr.shape[1])
            T = self._mat(T_in, i, n, d)
            z = self._mat(R_in, i, n, n).transpose() @ c
            diag = 0.0
            for k in range(cnt):
                j = nbr[i, k]
                r = self._rij(x, i, j, bx)
                a = 0.0
                if ti.static(kind == "classical"):
                    a = 2.0 * V[j] * r.dot(self._grad_w(r, h)) / r.norm_sqr()
                else:
                    gwt = self._vec3(gwt_in, i, k)
                    omega = V[j] * r.dot(gwt) / r.norm_sqr() ** 2
                    a = z.dot(2.0 * (omega * self._s(r) - V[j] * (T @ gwt)))
                a_out[i, k] = a
                diag -= a
            for k in range(cnt, nbr.shape[1]):
                a_out[i, k] = 0.0
            diag_out[i] = diag

    @ti.kernel
    def apply_laplacian(
        self,
        nbr: ti.types.ndarray(),
        count: ti.types.ndarray(),
        a_in: ti.types.ndarray(),
        p: ti.types.ndarray(),
        pin: ti.i32,
        out: ti.types.ndarray(),
    ):
        """``out_i = sum_j a_ij (p_j - p_i)``; row ``pin`` (if >= 0) is replaced by ``p_pin``."""
        for i in range(p.shape[0]):
            cnt = ti.min(count[i], nbr.shape[1])
            acc = 0.0
            for k in range(cnt):
                acc += a_in[i, k] * (p[nbr[i, k]] - p[i])
            out[i] = acc
            if i == pin:
                out[i] = p[i]

    @ti.kernel
    def shifting_displacement(
        self,
        x: ti.types.ndarray(),
        V: ti.types.ndarray(),
        nbr: ti.types.ndarray(),
        count: ti.types.ndarray(),
        box: ti.types.ndarray(),
        h: ti.f64,
        w_dx: ti.f64,
        coef: ti.f64,
        R_ps: ti.f64,
        n_ps: ti.f64,
        cap: ti.f64,
        out: ti.types.ndarray(),
    ):
        """PS-A particle shifting (Asai-group LS-SPH code, docs/isph.md §7):
        ``dr_i = -coef sum_j V_j [1 + R (w_ij / w(dx))^n] grad w_ij``, |dr_i| <= cap,
        with ``coef = C_PS U_max dt h``."""
        bx = self._box(box)
        for i in range(x.shape[0]):
            cnt = ti.min(count[i], nbr.shape[1])
            dr = ti.Vector.zero(ti.f64, self.dim)
            for k in range(cnt):
                j = nbr[i, k]
                r = self._rij(x, i, j, bx)
                w = self.kernel.w(r.norm(), h)
                dr -= coef * V[j] * (1.0 + R_ps * (w / w_dx) ** n_ps) * self._grad_w(r, h)
            nrm = dr.norm()
            if nrm > cap:
                dr *= cap / nrm
            for a in ti.static(range(self.dim)):
                out[i, a] = dr[a]

    @ti.func
    def _vec3(self, arr: ti.template(), i, k):
        return ti.Vector([arr[i, k, a] for a in ti.static(range(self.dim))])


def allocate_layout(N: int, cap: int, dim: int) -> dict[str, np.ndarray]:
    """NumPy buffers for one layout (geometry + solve operator outputs)."""
    n = n_unknowns(dim)
    z = np.zeros
    return dict(
        L=z((N, dim, dim)), gwt=z((N, cap, dim)), G=z((N, n, dim)), T=z((N, n, dim)),
        M=z((N, n, n)), condA=z(N), flags=z(N, dtype=np.int32), R=z((N, n, n)), lam=z(N),
        dH=z(N), cond=z(N), sigma_min=z(N),
    )


def allocate_fields(N: int, K: int, dim: int) -> dict[str, np.ndarray]:
    n = n_unknowns(dim)
    z = np.zeros
    return dict(
        g1=z((N, K, dim)), y=z((N, K, n)), x=z((N, K, n)), g2=z((N, K, dim)), lap=z((N, K)),
        lap_ni=z((N, K)), lap_sum=z((N, K)), lam_fields=z((N, K)),
    )
