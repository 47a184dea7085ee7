"""Per-particle dense solves and symmetric eigenproblems as ``@ti.func``s.

Taichi 1.7.4 solves only 2x2/3x3 systems (``ti.solve``) and inverts only up to 4x4, but the 3D
moment matrix is 6x6 (docs/operators.md §8.2). These routines work for any small n. They use
run-time loops over local matrices (dynamic indexing): fully unrolled 6x6 versions compiled
10-50x slower (measured: 2.4 s vs 0.2 s for Gauss-Jordan, 4.0 s vs 0.7 s for Jacobi) for a
run-time gain that does not matter next to the neighbour loops. Tested against NumPy in
``tests/test_linalg.py``.
"""

import taichi as ti

JACOBI_SWEEPS = 10  # cyclic Jacobi converges quadratically; 10 sweeps reach f64 round-off, n <= 6


@ti.func
def gauss_jordan(A_in: ti.template(), B_in: ti.template()):
    """Solve ``A X = B`` (A: n x n, B: n x m) by Gauss-Jordan elimination, partial pivoting.

    Returns ``(X, rel_pivot)`` with ``rel_pivot = min_k |pivot_k| / max_ij |A_ij|``: 0 for an
    exactly singular (or zero) matrix, in which case the affected rows of X are 0 and the
    caller applies its documented fallback.
    """
    A = A_in * 1.0
    B = B_in * 1.0
    n = ti.static(A.n)
    m = ti.static(B.m)
    scale = 0.0
    for r in range(n):
        for c in range(n):
            scale = ti.max(scale, ti.abs(A[r, c]))
    min_piv = ti.math.inf
    for k in range(n):
        p = k
        best = ti.abs(A[k, k])
        for r in range(k + 1, n):
            if ti.abs(A[r, k]) > best:
                best = ti.abs(A[r, k])
                p = r
        if p != k:
            for c in range(n):
                tmp = A[k, c]
                A[k, c] = A[p, c]
                A[p, c] = tmp
            for c in range(m):
                tmp = B[k, c]
                B[k, c] = B[p, c]
                B[p, c] = tmp
        piv = A[k, k]
        min_piv = ti.min(min_piv, ti.abs(piv))
        inv = 0.0
        if piv != 0.0:
            inv = 1.0 / piv
        for c in range(n):
            A[k, c] *= inv
        for c in range(m):
            B[k, c] *= inv
        for r in range(n):
            if r != k:
                f = A[r, k]
                for c in range(n):
                    A[r, c] -= f * A[k, c]
                for c in range(m):
                    B[r, c] -= f * B[k, c]
    rel = 0.0
    if scale > 0.0:
        rel = min_piv / scale
    return B, rel


@ti.func
def sym_eig(S_in: ti.template()):
    """Eigen-decomposition of a symmetric matrix by cyclic Jacobi rotations.

    Returns ``(evals, V)`` with ``S = V diag(evals) V^T`` (eigenvalues unsorted, eigenvectors in
    the columns of V). Rotation as in Golub & Van Loan §8.5 (tau = (s_qq - s_pp) / 2 s_pq,
    t = sign(tau) / (|tau| + sqrt(1 + tau^2))).
    """
    S = S_in * 1.0
    n = ti.static(S.n)
    V = ti.Matrix.identity(ti.f64, n)
    for _ in range(JACOBI_SWEEPS):
        for p in range(n):
            for q in range(p + 1, n):
                apq = S[p, q]
                if ti.abs(apq) > 1e-300:
                    tau = (S[q, q] - S[p, p]) / (2.0 * apq)
                    t = 1.0 / (ti.abs(tau) + ti.sqrt(tau * tau + 1.0))
                    if tau < 0.0:
                        t = -t
                    c = 1.0 / ti.sqrt(t * t + 1.0)
                    s = t * c
                    for k in range(n):
                        skp = S[k, p]
                        skq = S[k, q]
                        S[k, p] = c * skp - s * skq
                        S[k, q] = s * skp + c * skq
                    for k in range(n):
                        spk = S[p, k]
                        sqk = S[q, k]
                        S[p, k] = c * spk - s * sqk
                        S[q, k] = s * spk + c * sqk
                    for k in range(n):
                        vkp = V[k, p]
                        vkq = V[k, q]
                        V[k, p] = c * vkp - s * vkq
                        V[k, q] = s * vkp + c * vkq
    evals = ti.Vector([S[k, k] for k in ti.static(range(n))])
    return evals, V


@ti.func
def singular_value_range(M: ti.template()):
    """``(sigma_min, sigma_max)`` of a square matrix, from the eigenvalues of ``M^T M``."""
    ev, _ = sym_eig(M.transpose() @ M)
    lo = ti.math.inf
    hi = 0.0
    for k in ti.static(range(ev.n)):
        lo = ti.min(lo, ev[k])
        hi = ti.max(hi, ev[k])
    return ti.sqrt(ti.max(lo, 0.0)), ti.sqrt(ti.max(hi, 0.0))


@ti.func
def determinant(A_in: ti.template()):
    """``det A`` by Gaussian elimination with partial pivoting (the product of the pivots, sign
    from the row swaps): any n, where ``Matrix.determinant`` stops at 4x4 (the 3D 6x6 M_i)."""
    B = A_in * 1.0
    n = ti.static(B.n)
    det = 1.0
    for k in range(n):
        p = k
        for r in range(k + 1, n):
            if ti.abs(B[r, k]) > ti.abs(B[p, k]):
                p = r
        if p != k:
            det = -det
            for c in range(n):
                tmp = B[k, c]
                B[k, c] = B[p, c]
                B[p, c] = tmp
        piv = B[k, k]
        det *= piv
        if piv != 0.0:
            for r in range(k + 1, n):
                f = B[r, k] / piv
                for c in range(n):
                    B[r, c] -= f * B[k, c]
    return det
