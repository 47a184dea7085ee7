"""Unrolled dense solves and Jacobi eigenvalues against NumPy."""

import numpy as np
import pytest
import taichi as ti

from taichi_sph2.linalg.dense import gauss_jordan, singular_value_range, sym_eig
from tolerances import LINALG_REL


def _kernel(n):
    @ti.kernel
    def run(A: ti.types.ndarray(), B: ti.types.ndarray(), X: ti.types.ndarray(),
            rel: ti.types.ndarray(), ev: ti.types.ndarray(), sv: ti.types.ndarray()):
        for i in range(A.shape[0]):
            a = ti.Matrix([[A[i, r, c] for c in ti.static(range(n))] for r in ti.static(range(n))])
            b = ti.Matrix([[B[i, r, c] for c in ti.static(range(n))] for r in ti.static(range(n))])
            x, rp = gauss_jordan(a, b)
            for r in ti.static(range(n)):
                for c in ti.static(range(n)):
                    X[i, r, c] = x[r, c]
            rel[i] = rp
            e, _ = sym_eig(a.transpose() @ a)
            for r in ti.static(range(n)):
                ev[i, r] = e[r]
            lo, hi = singular_value_range(a)
            sv[i, 0] = lo
            sv[i, 1] = hi

    return run


@pytest.mark.parametrize("n", [2, 3, 6])
def test_solve_and_eigen_match_numpy(n, rng):
    A = rng.normal(size=(200, n, n)) + 3 * np.eye(n)
    B = rng.normal(size=(200, n, n))
    X, rel, ev, sv = np.zeros_like(A), np.zeros(200), np.zeros((200, n)), np.zeros((200, 2))
    _kernel(n)(A, B, X, rel, ev, sv)
    Xr = np.linalg.solve(A, B)
    assert np.abs(X - Xr).max() < LINALG_REL * np.abs(Xr).max() * np.linalg.cond(A).max()
    evr = np.linalg.eigvalsh(np.einsum("nji,njk->nik", A, A))
    assert np.abs(np.sort(ev, axis=1) - evr).max() < LINALG_REL * evr.max()
    s = np.linalg.svd(A, compute_uv=False)
    assert np.allclose(sv[:, 0], s[:, -1], rtol=1e-9)
    assert np.allclose(sv[:, 1], s[:, 0], rtol=1e-12)
    assert np.all(rel > 0)


def test_singular_matrix_reports_zero_pivot():
    A = np.zeros((1, 3, 3))
    A[0, 0, 0] = 1.0
    A[0, 1, 1] = 1.0  # rank 2
    B = np.eye(3)[None]
    X, rel, ev, sv = np.zeros_like(A), np.zeros(1), np.zeros((1, 3)), np.zeros((1, 2))
    _kernel(3)(A, B, X, rel, ev, sv)
    assert rel[0] == 0.0
    assert np.all(np.isfinite(X))


@pytest.mark.parametrize("n", [3, 6])
def test_determinant_matches_numpy_beyond_taichis_4x4_limit(n, rng):
    """``determinant`` (product of the pivots) for the 3D 6x6 moment matrix, singular included."""
    from taichi_sph2.linalg.dense import determinant

    @ti.kernel
    def run(A: ti.types.ndarray(), out: ti.types.ndarray()):
        for i in range(A.shape[0]):
            out[i] = determinant(ti.Matrix([[A[i, r, c] for c in ti.static(range(n))]
                                            for r in ti.static(range(n))]))

    A = rng.normal(size=(100, n, n))
    A[0] = 0.0
    A[1, -1] = A[1, 0]  # rank-deficient
    out = np.zeros(100)
    run(A, out)
    ref = np.linalg.det(A)
    assert np.abs(out - ref).max() < LINALG_REL * np.abs(ref).max()
    assert out[0] == 0.0 and abs(out[1]) < LINALG_REL
