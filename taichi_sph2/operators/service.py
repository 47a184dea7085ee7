"""Shared machinery behind the public API and the simulation effects.

:func:`engine_for` caches compiled engines per Taichi runtime, dimension and kernel;
:func:`compiled_regularizer` maps a regularizer to the canonical instance of its compile-time
structure (template arguments are keyed by identity); :func:`compute_layout` and
:func:`compute_fields` run the geometry/solve-operator and the per-field kernels;
:class:`Operators` keeps one layout per particle configuration for a time-stepping run.
"""

import numpy as np

from taichi_sph2 import runtime
from taichi_sph2.operators.monomials import n_unknowns, trace_selector

DEFAULT_CAPACITY = {2: 64, 3: 192}  # docs/operators.md §3.3 buffer sizes; grown on overflow

_cache: dict = {}


def lattice_operator(reg, dim: int, kernel: str, h_over_dx: float):
    """``(H0, H0^-1)`` for ``reg`` (lattice by default, continuum if ``reg.h0`` says so)."""
    from taichi_sph2.operators.reference import continuum_moment_matrix, lattice_moment_matrix

    if getattr(reg, "h0", "lattice") == "continuum":
        H0 = continuum_moment_matrix(dim)
    else:
        H0 = lattice_moment_matrix(dim, kernel, h_over_dx)
    if hasattr(reg, "kappa_h0"):
        reg.kappa_h0 = float(np.linalg.cond(H0))
    if hasattr(reg, "sigma0"):
        reg.sigma0 = float(np.linalg.svd(H0, compute_uv=False).min())
    return H0, np.linalg.inv(H0)


def engine_for(dim: int, kernel_name: str):
    from taichi_sph2.kernels import make_kernel
    from taichi_sph2.operators.sph2 import SPH2Engine
    from taichi_sph2.particles.neighbors import CellList

    key = (runtime.generation(), "engine", dim, kernel_name)
    if key not in _cache:
        _cache[key] = (SPH2Engine(dim, make_kernel(kernel_name, dim)), CellList(dim))
    return _cache[key]


def compiled_regularizer(reg):
    """The canonical instance for ``reg``'s compile-time structure (a template argument is
    keyed by object identity, so reusing one instance per structure avoids recompiles)."""
    key = (runtime.generation(), "reg", reg.static_key())
    return _cache.setdefault(key, reg)


def compute_layout(engine, reg, x, V, h, lam_A, domain, nl, H0, H0inv, P_prev=None,
                   diagnostics=True):
    """Geometry and the regularized solve operator. ``diagnostics=False`` skips kappa(A_i),
    kappa(M_i) and sigma_min (two Jacobi eigensolves per particle; left NaN)."""
    from taichi_sph2.operators.sph2 import allocate_layout

    N, dim = x.shape
    lay = allocate_layout(N, nl.capacity, dim)
    box = domain.box_array()
    if not diagnostics:
        lay["condA"][:] = np.nan
    engine.geometry(
        x, V, nl.nbr, nl.count, box, h, float(lam_A), int(diagnostics), lay["L"], lay["gwt"], lay["G"], lay["T"],
        lay["M"], lay["condA"], lay["flags"],
    )
    lay.update(solve_operator(engine, reg, lay, H0, H0inv, P_prev, diagnostics))
    return lay


def solve_operator(engine, reg, lay, H0, H0inv, P_prev=None, diagnostics=True) -> dict:
    """The regularizer's solve operator ``R_i`` (and lam_i, ||dH_i||, kappa(M_i)) from an
    existing layout's moment matrices: a second regularizer on the same layout (the pressure
    solve's linear substitute) costs no second geometry pass. ``flags`` are updated in place."""
    N, n = lay["M"].shape[0], lay["M"].shape[1]
    out = {k: np.zeros_like(lay[k]) for k in ("R", "lam", "dH")}
    out["cond"] = np.full(N, np.nan)
    out["sigma_min"] = np.full(N, np.nan)
    aux_in = np.zeros((N, n, n)) if P_prev is None else np.ascontiguousarray(P_prev)
    out["aux_out"] = np.zeros((N, n, n))
    engine.solve_operator(
        compiled_regularizer(reg), np.ascontiguousarray(reg.params(), dtype=np.float64),
        lay["M"], H0, H0inv, out["R"], out["lam"], out["dH"], out["cond"], out["sigma_min"],
        lay["flags"], aux_in, out["aux_out"], int(diagnostics),
    )
    return out


def compute_fields(engine, reg, x, V, h, domain, nl, lay, phi, b=None):
    from taichi_sph2.operators.sph2 import allocate_fields

    N, dim = x.shape
    K = phi.shape[1]
    flds = allocate_fields(N, K, dim)
    n = n_unknowns(dim)
    b = np.zeros((N, K, n)) if b is None else np.ascontiguousarray(b)
    stats = np.zeros((N, K, n * n + n + 2) if reg.pooled else (1, 1, 1))
    engine.fields(
        compiled_regularizer(reg), np.ascontiguousarray(reg.params(), dtype=np.float64),
        x, V, nl.nbr, nl.count, domain.box_array(), h, lay["gwt"], lay["G"], lay["R"], b,
        np.ascontiguousarray(phi), flds["g1"], flds["y"], flds["x"], flds["g2"], flds["lap"],
        flds["lap_ni"], flds["lap_sum"], flds["lam_fields"], lay["lam"], stats,
    )
    if reg.pooled:  # one lambda per field over all particles, then the same per-particle solve
        xs, lam = reg.pool(stats)
        flds["x"][:] = xs
        flds["lam_fields"][:] = lam[None, :]
        flds["g2"][:] = flds["g1"] - 0.5 * np.einsum("ina,ifn->ifa", lay["G"], xs)
        flds["lap"][:] = xs @ trace_selector(dim)
    if reg.data_driven and not reg.hybrid:  # lambda chosen per field: report the first field's
        lay["lam"][:] = flds["lam_fields"][:, 0]
    return flds




class Operators:
    """One particle configuration at a time, for a time-stepping run.

    :meth:`update` rebuilds neighbours, geometry and the solve operator for new positions;
    :meth:`apply` evaluates fields on that layout. A stateful regularizer (``kalman``) keeps its
    mean per named field ``group`` (the covariance recursion is data-independent, so one P per
    particle serves every group); stateless runs allocate no such state. The pressure solve
    needs a solve operator linear in y: affine or data-driven regularizers are replaced there
    by ``ppe_regularizer`` (name, options); default the paper's memoryless rule
    (``adaptive``, ``rule=paper``), docs/regularizers.md §1.4.
    """

    def __init__(self, dim, kernel, regularizer, regularizer_options, h, dx, domain,
                 capacity=None, lam_A=0.0, on_overflow="grow",
                 ppe_regularizer=("adaptive", {"rule": "paper"})):
        from taichi_sph2.regularizers import make_regularizer

        self.dim, self.kernel_name, self.h, self.dx = dim, kernel, float(h), float(dx)
        self.domain = domain
        self.engine, self.cells = engine_for(dim, kernel)
        self.reg = make_regularizer(regularizer, dim, **dict(regularizer_options or {}))
        self.H0, self.H0inv = lattice_operator(self.reg, dim, kernel, self.h / self.dx)
        self.capacity = int(capacity or DEFAULT_CAPACITY[dim])
        self.lam_A = float(lam_A)
        self.on_overflow = on_overflow
        self.stateful = bool(self.reg.affine)
        self.linear = not (self.reg.affine or self.reg.data_driven)
        ppe_name, ppe_options = ppe_regularizer
        self._ppe_reg = (None if self.linear
                         else make_regularizer(ppe_name, dim, **dict(ppe_options)))
        self._P = None
        self._means: dict[str, np.ndarray] = {}
        self.layout = None
        self._ppe = None
        self._ppe_clip = None
        self.nl = None
        self.n_layouts = 0

    def allocated_state(self) -> list[str]:
        """Names of the regularizer state arrays this run holds (empty without kalman)."""
        return (["kalman.P"] + [f"kalman.mean[{g}]" for g in self._means]) if self.stateful else []

    def permute(self, perm) -> None:
        """The particles were reordered (``reorder`` effect): carry the history along and drop
        the layout, which the next ``update`` rebuilds in the new order."""
        if self._P is not None:
            self._P = np.ascontiguousarray(self._P[perm])
        self._means = {g: np.ascontiguousarray(m[perm]) for g, m in self._means.items()}
        self.layout = None
        self._ppe = None

    def update(self, x, V, diagnostics: bool = True, advance_history: bool = True):
        """New layout at ``x``. ``advance_history=False`` (a second layout within the same time
        step, e.g. for shifting) predicts from the stored Kalman covariance without replacing
        it, so the filter takes one step per time step."""
        self.x = np.ascontiguousarray(x, dtype=np.float64)
        self.V = np.ascontiguousarray(V, dtype=np.float64)
        self.nl = self.cells.build(self.x, self.engine.kernel.support_radius(self.h), self.domain,
                                   self.capacity, on_overflow=self.on_overflow)
        # next step's capacity: 1.25x the largest count (grown lists stay grown; a list that
        # is mostly empty costs memory traffic in every pair loop, 2x in the layout at 40k).
        # In ``error`` mode the configured capacity is kept, so the check keeps its meaning.
        if self.on_overflow == "grow":
            self.capacity = max(self.nl.max_count + self.nl.max_count // 4 + 1, 8)
        if self.stateful:
            self.reg.initialising = self._P is None
        self.layout = compute_layout(self.engine, self.reg, self.x, self.V, self.h, self.lam_A,
                                     self.domain, self.nl, self.H0, self.H0inv, self._P,
                                     diagnostics=diagnostics)
        if self.stateful and advance_history:
            self._P = self.layout["aux_out"].copy()
        self._ppe = None
        self._ppe_clip = None
        self.n_layouts += 1
        return self.layout

    def apply(self, phi, group: str | None = None, commit: bool = True) -> dict:
        """Operators on ``phi`` (N, K) for the current layout; arrays in (N, K, ...) order.
        With a stateful regularizer, ``group``'s stored mean is the prior; ``commit=False``
        uses it without storing the new estimate (a second evaluation within a time step)."""
        phi = np.ascontiguousarray(phi, dtype=np.float64)
        phi = phi[:, None] if phi.ndim == 1 else phi
        b = None
        if (self.stateful and group is not None and group in self._means
                and not self.reg.initialising):
            b = self.reg.offset(self.layout["R"], self.layout["M"], self._means[group])
        out = compute_fields(self.engine, self.reg, self.x, self.V, self.h, self.domain,
                             self.nl, self.layout, phi, b)
        if self.stateful and group is not None and commit:
            self._means[group] = out["x"].copy()
        return out

    # -- pressure Poisson operator ------------------------------------------------------------
    def _ppe_solve_operator(self):
        if self.linear:
            return self.layout["R"]
        return solve_operator(self.engine, self._ppe_reg, self.layout, self.H0, self.H0inv,
                              diagnostics=False)["R"]

    def laplacian_matrix(self, clip_negative: bool = False, kind: str = "sph2"):
        """``(a_ij, diag_i)`` of ``<lap p>_i = sum_j a_ij (p_j - p_i)`` for this layout.

        ``clip_negative`` drops negative off-diagonal coefficients (an M-matrix again; rows
        still sum to zero), giving up consistency where the SPH(2) stencil lost positivity."""
        if self._ppe is None or self._ppe_clip != (clip_negative, kind):
            self._ppe_clip = (clip_negative, kind)
            N = len(self.x)
            a = np.zeros((N, self.nl.capacity))
            diag = np.zeros(N)
            R = self._ppe_solve_operator() if kind == "sph2" else self.layout["R"]
            self.engine.laplacian_coefficients(
                kind, self.x, self.V, self.nl.nbr, self.nl.count, self.domain.box_array(),
                self.h, self.layout["gwt"], self.layout["T"], R, a, diag)
            if clip_negative:
                a = np.maximum(a, 0.0)
                diag = -a.sum(axis=1)
            self._ppe = (a, diag)
        return self._ppe

    def laplacian_apply(self, p, pin=-1):
        a, _ = self._ppe
        out = np.zeros_like(p)
        self.engine.apply_laplacian(self.nl.nbr, self.nl.count, a,
                                    np.ascontiguousarray(p), int(pin), out)
        return out
