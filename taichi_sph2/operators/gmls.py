"""A higher-order gradient for the orthogonal projection's divergence: generalized moving least
squares (GMLS) on the particles' support frames (docs/operators.md §10).

For particle ``i`` with support frame ``B_i`` (the identity for the fixed support; the
deformation support's ellipse, docs/operators.md §9) and neighbour ``j`` at ``r_ij = x_j - x_i``,
``rho_ij = B_i r_ij`` and ``H = s h`` (``s`` the GMLS support multiple, >= 1), the fit

    min over a   sum_j w_ij (phi_j - phi_i - a . p(rho_ij / H))^2,
    w_ij = V_j f(|rho_ij| / H)    (f the run's kernel shape, zero outside its support),

with ``p`` the ``n`` monomials of total degree 1 ... m (``n = 14`` in 2D at m = 4) has the
normal equations ``M_i a = sum_j w_ij p_ij (phi_j - phi_i)``, ``M_i = sum_j w_ij p_ij p_ij^T``.
The gradient is the degree-1 part of ``a`` mapped back to physical coordinates:

    (G phi)_i = sum_j c_ij (phi_j - phi_i),   c_ij = B_i^T E M_i^-1 p_ij w_ij / H,

``E`` the rows of the d linear monomials. It is exact for every polynomial of degree <= m on
any layout where ``M_i`` is invertible (Mirzaei, Schaback & Dehghan 2012, IMA J. Numer. Anal.
32:983; Trask, Perego & Bochev 2017, SIAM J. Sci. Comput. 39:A479, build a staggered
meshless divergence and gradient from such fits). With ``m = 2`` it is a quadratic-exact gradient like
SPH(2)'s, but a different estimator (a kernel-weighted fit, not SPH(2)'s corrected kernel
gradients).

Why it exists: on the stretched layouts of the dynamic Taylor-Green run the SPH(2) divergence's
truncation error is what the projection turns into velocity error (docs/results_dynamic_support.md
§4.4). NumPy/SciPy (batched dense solves, sparse assembly), outside the Taichi kernels: it
builds a sparse matrix once per step for a SciPy solve, like the projection it serves.
"""

import itertools

import numpy as np

#: most monomial degree accepted (the fits grow as (m + d)! / (m! d!) unknowns)
MAX_ORDER = 6
#: doubles per (batch, capacity, n) work array of the dense solves (2**24: 128 MB)
_BATCH_DOUBLES = 2**24


def exponents(dim: int, order: int) -> np.ndarray:
    """Multi-indices ``(n, d)`` of total degree 1 ... ``order``, the linear ones first in axis
    order (so rows 0 ... d-1 of ``M^-1`` give the gradient)."""
    out = [e for deg in range(1, order + 1)
           for e in itertools.product(range(deg + 1), repeat=dim) if sum(e) == deg]
    out.sort(key=lambda e: (sum(e), [-k for k in e]))
    return np.array(out, dtype=np.int64)


def n_monomials(dim: int, order: int) -> int:
    """``n``: the fit's unknowns (2D: 2, 5, 9, 14, 20, 27 for m = 1 ... 6)."""
    return len(exponents(dim, order))


def _monomials(z: np.ndarray, exps: np.ndarray) -> np.ndarray:
    """``p(z)`` for ``z[..., d]`` -> ``[..., n]`` (products of a table of powers)."""
    order = int(exps.max())
    pw = np.empty(z.shape + (order + 1,))
    pw[..., 0] = 1.0
    for k in range(1, order + 1):
        pw[..., k] = pw[..., k - 1] * z
    out = pw[..., 0, exps[:, 0]]
    for a in range(1, z.shape[-1]):
        out = out * pw[..., a, exps[:, a]]
    return out


def gmls_gradient(x, V, nbr, count, domain, frames, H, order, shape, q_max=2.0):
    """``([G_x, G_y(, G_z)], info)``: SciPy CSR matrices with ``(G_a phi)_i = sum_j c_ij,a
    (phi_j - phi_i)`` (module docstring). ``nbr``/``count``: neighbour lists that hold every
    ``j`` with ``|B_i r_ij| < q_max H``; ``frames``: ``(N, d, d)`` or None (identity);
    ``shape``: the kernel's ``f(q)`` (NumPy), supported on ``q < q_max`` (the kernel's support
    radius over ``h``). ``info``: ``cond_max`` (largest condition number of the ``M_i``) and
    ``neighbours_min`` (fewest pairs with a weight).

    Raises ``ValueError`` if some particle has fewer weighted neighbours than unknowns, or a
    singular moment matrix (e.g. neighbours on one line): its fit is undetermined."""
    from taichi_sph2.linalg.amg import pressure_csr

    if not 1 <= int(order) <= MAX_ORDER:
        raise ValueError(f"gmls order={order} must be in 1..{MAX_ORDER}")
    x = np.asarray(x, dtype=np.float64)
    N, d = x.shape
    exps = exponents(d, int(order))
    n = len(exps)
    cap = nbr.shape[1]
    coef = np.zeros((N, cap, d))        # c_ij on the neighbour lists (zero where w_ij = 0)
    cond_max, nmin = 0.0, np.inf
    batch = max(1, _BATCH_DOUBLES // max(1, cap * n))
    for lo in range(0, N, batch):
        hi = min(N, lo + batch)
        idx = np.arange(lo, hi)
        valid = np.arange(cap)[None, :] < count[idx, None]
        j = np.where(valid, nbr[idx], 0)
        r = domain.min_image_np(x[j] - x[idx, None, :])
        rho = r if frames is None else r @ np.swapaxes(frames[idx], 1, 2)
        q = np.linalg.norm(rho, axis=-1) / H
        w = np.where(valid & (q < q_max), shape(np.minimum(q, q_max)) * V[j], 0.0)
        n_w = np.count_nonzero(w > 0, axis=1)
        if n_w.min() < n:
            i = int(idx[np.argmin(n_w)])
            raise ValueError(f"gmls: particle {i} has {int(n_w.min())} weighted neighbours, fewer "
                             f"than the {n} unknowns of an order-{order} fit; enlarge its support")
        nmin = min(nmin, int(n_w.min()))
        P = _monomials(rho / H, exps)                       # (b, cap, n)
        Pw = P * w[..., None]
        M = np.swapaxes(Pw, 1, 2) @ P                        # (b, n, n), symmetric
        ev = np.linalg.eigvalsh(M)
        cond = ev[:, -1] / np.maximum(ev[:, 0], 0.0)      # inf where M is singular
        if not np.isfinite(cond).all() or cond.max() > 1.0 / np.finfo(float).eps:
            i = int(idx[np.argmax(np.where(np.isfinite(cond), cond, np.inf))])
            raise ValueError(f"gmls: particle {i} has a singular moment matrix (kappa = "
                             f"{cond.max():.3g}) for an order-{order} fit; its neighbours do not "
                             "determine the polynomial")
        cond_max = max(cond_max, float(cond.max()))
        # the first d rows of M^-1 (M symmetric): M Y = E^T, then c_ij = B_i^T Y^T p_ij w_ij / H
        E = np.zeros((len(idx), n, d))
        E[:, np.arange(d), np.arange(d)] = 1.0
        Y = np.linalg.solve(M, E)                               # (b, n, d)
        if frames is not None:
            Y = Y @ frames[idx]                                 # Y B_i: c = (Y B_i)^T p w / H
        coef[idx] = (Pw @ Y) / H                                # (b, cap, d); 0 where w = 0
    # (G_a phi)_i = sum_j c_ij,a (phi_j - phi_i): the diagonal is minus the row sum
    G = [pressure_csr(coef[..., a], -coef[..., a].sum(axis=1), nbr, count) for a in range(d)]
    return G, {"cond_max": cond_max, "neighbours_min": int(nmin)}
