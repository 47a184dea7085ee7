"""Unrolled dense solves and Jacobi eigenvalues against NumPy."""

import numpy as np
import pytest
import taichi as ti

from taichi_sph2.linalg.dense import gauss_jordan, singular_value_range, sym_eig
from tolerances import FACTOR_F32_COND_EPS, LINALG_REL, PCG_TRUE_RESIDUAL_REL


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


# n = 6 (3.8 s) in the slow tier: default tier under 3 min (tiering of 2026-12-22)
@pytest.mark.parametrize("n", [2, 3, pytest.param(6, marks=pytest.mark.slow)])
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


def _spd(n, seed):
    import scipy.sparse as sp

    rng = np.random.default_rng(seed)
    A = sp.random(n, n, density=0.05, random_state=seed)
    return (A @ A.T + sp.identity(n) * 0.5).tocsr(), rng


def test_pcg_and_its_columns_solve_to_the_tolerance():
    """The package's CG (callables, one system or several columns at once) against a direct
    solve; a column already converged is not moved."""
    from taichi_sph2.linalg.cg import pcg, pcg_columns

    A, rng = _spd(120, 3)
    dense = A.toarray()
    b = rng.normal(size=(120, 3))
    want = np.linalg.solve(dense, b)
    d = A.diagonal()
    x, its, ok = pcg(lambda p: A @ p, b[:, 0], lambda r: r / d, rtol=1e-12, maxiter=500)
    assert ok and its > 1 and np.abs(x - want[:, 0]).max() <= 1e-8 * np.abs(want).max()
    X0 = np.zeros_like(b)
    X0[:, 1] = want[:, 1]
    X, its, ok = pcg_columns(lambda P: A @ P, b, lambda R: R / d[:, None], X0=X0,
                             atol=1e-12 * np.linalg.norm(b, axis=0), maxiter=500)
    assert ok and np.abs(X - want).max() <= 1e-8 * np.abs(want).max()
    assert np.array_equal(X[:, 1], want[:, 1])


def test_reused_factor_rule_checkpoint_and_permutation():
    """The refactor rule reads iteration counts only; a restored or permuted factor solves
    as the original did (so restarts and reorders repeat the solves bit for bit)."""
    from taichi_sph2.linalg.factor import ReusedFactor

    A, rng = _spd(80, 5)
    f = ReusedFactor(refactor_iterations=4, max_age=3, backend="superlu", precision="f64")
    solve = f.preconditioner(80, lambda: A)
    assert f.refactored and f.made_by == "superlu"
    r = rng.normal(size=80)
    assert np.abs(A @ solve(r) - r).max() <= 1e-10 * np.abs(r).max()
    f.report(3)                         # the first solve with this factor: 3 iterations
    f.preconditioner(80, lambda: A)
    assert not f.refactored
    f.report(5)                         # > 4 but < 2 x 3: a fresh factor would not help
    f.preconditioner(80, lambda: A)
    assert not f.refactored
    f.report(7)                         # > 4 and >= 2 x 3
    f.preconditioner(80, lambda: A)
    assert f.refactored
    for _ in range(2):
        f.report(1)
        f.preconditioner(80, lambda: A)
    assert not f.refactored
    f.report(1)
    f.preconditioner(80, lambda: A)
    assert f.refactored                 # max_age solves old
    g = ReusedFactor(refactor_iterations=4, max_age=3, backend="superlu", precision="f64")
    g.restore(f.checkpoint("p_"), "p_")
    assert np.array_equal(g.preconditioner(80, lambda: 0 / 0)(r), f.preconditioner(80, lambda: A)(r))
    perm = rng.permutation(80)
    f.permute(perm)
    Ap = A[perm][:, perm]
    assert np.abs(Ap @ f.preconditioner(80, lambda: 0 / 0)(r) - r).max() <= 1e-10 * np.abs(r).max()


def test_reused_factor_cost_rule_counts_the_iterations_beyond_the_fresh_factor():
    """refactor_cost: a new factor once the iterations beyond the first solve's, summed since
    the factor was made, reach the cost; a restart carries the sum."""
    from taichi_sph2.linalg.factor import ReusedFactor

    A, _ = _spd(40, 3)
    f = ReusedFactor(refactor_iterations=100, max_age=100, backend="superlu", refactor_cost=5)
    f.preconditioner(40, lambda: A)
    f.report(8)                          # fresh: 8 iterations, nothing beyond
    for its, due in ((9, False), (10, False), (8, False), (10, True)):   # sums 1, 3, 3, 5
        f.preconditioner(40, lambda: A)
        assert not f.refactored
        f.report(its)
        assert f.due(40) is due
    g = ReusedFactor(refactor_iterations=100, max_age=100, backend="superlu", refactor_cost=5)
    g.restore(f.checkpoint("h_"), "h_")
    assert g.due(40)
    f.preconditioner(40, lambda: A)
    assert f.refactored and not f.due(40)
    with pytest.raises(ValueError, match="refactor_cost"):
        ReusedFactor(refactor_cost=0)


def test_a_single_precision_factor_preconditions_cg_to_the_same_double_tolerance():
    """precision=f32: the factor's solve is the inverse to ~cond(A) x f32's rounding, and CG
    with it meets the f64 tolerance in about the iterations of the f64 factor (the products and
    residuals stay f64)."""
    import scipy.sparse as sp

    from taichi_sph2.linalg.cg import pcg
    from taichi_sph2.linalg.factor import factorize

    A, rng = _spd(200, 7)
    b = rng.normal(size=200)
    want = np.linalg.solve(A.toarray(), b)
    s64, _ = factorize(A, "superlu", "f64")
    s32, _ = factorize(A, "superlu", "f32")
    assert s32(b).dtype == np.float64
    cond = np.linalg.cond(A.toarray())
    bound = FACTOR_F32_COND_EPS * cond * np.finfo(np.float32).eps
    assert np.abs(s32(b) - want).max() <= bound * np.abs(want).max()
    B = A + 0.05 * sp.diags(rng.uniform(size=200))   # a later step's matrix: the factor is older
    for solve in (s64, s32):
        x, its, ok = pcg(lambda v: B @ v, b, solve, rtol=1e-12, maxiter=100)
        assert ok and np.linalg.norm(B @ x - b) <= PCG_TRUE_RESIDUAL_REL * np.linalg.norm(b)
    its64 = pcg(lambda v: B @ v, b, s64, rtol=1e-12, maxiter=100)[1]
    its32 = pcg(lambda v: B @ v, b, s32, rtol=1e-12, maxiter=100)[1]
    assert its32 <= its64 + 2
    with pytest.raises(ValueError, match="precision"):
        factorize(A, "superlu", "f16")


def test_a_refreshed_factor_is_this_steps_f64_factor_and_a_restart_keeps_its_precision():
    """refresh (the retry of a stalled solve): a double-precision factor of the given matrix,
    counted as this step's; a checkpoint of it restores the same f64 solve."""
    from taichi_sph2.linalg.factor import ReusedFactor

    A, rng = _spd(60, 11)
    f = ReusedFactor(backend="superlu")              # f32 by default
    r = rng.normal(size=60)
    s32 = f.preconditioner(60, lambda: A)
    assert np.abs(A @ s32(r) - r).max() > 1e-12 * np.abs(r).max()   # f32: not exact
    s64 = f.refresh(lambda: A)
    assert f.refactored and not f.due(60)
    assert np.abs(A @ s64(r) - r).max() <= 1e-10 * np.abs(r).max()
    g = ReusedFactor(backend="superlu")
    g.restore(f.checkpoint("h_"), "h_")
    assert np.array_equal(g.preconditioner(60, lambda: 0 / 0)(r), s64(r))
