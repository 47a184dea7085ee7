"""Jacobi-preconditioned conjugate gradients (SciPy) with the iteration count, for the
symmetric positive definite systems of ``orthogonal_projection`` (``(S + eps I) psi = D u*``,
docs/isph.md §4.7) and ``hyperviscosity`` (``(V + dt nu4 L^T V L) u** = V u*``, §3.1)."""

import numpy as np


def jacobi_cg(A, b, diag, x0=None, rtol=1e-10, maxiter=2000):
    """``(x, iterations, converged)`` of ``A x = b`` to ``||r|| <= rtol ||b||`` (``atol`` 0),
    preconditioned by ``diag`` (the diagonal of ``A``). ``A``: a matrix or a LinearOperator;
    ``converged``: SciPy's ``info == 0`` and a finite ``x``."""
    import scipy.sparse.linalg as spla

    M = spla.LinearOperator((len(b), len(b)), matvec=lambda r: r / diag, dtype=float)
    n = [0]

    def count(_):
        n[0] += 1

    x, info = spla.cg(A, b, x0=x0, rtol=rtol, atol=0.0, maxiter=maxiter, M=M, callback=count)
    return x, n[0], info == 0 and bool(np.isfinite(x).all())
