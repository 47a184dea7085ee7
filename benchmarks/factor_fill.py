"""The fill and the solve cost of the reused factors of the default Taylor-Green scheme
(BENCHMARKS.md §24): runs the quick start's scene for 300 steps, takes the matrices the
projection's and the hyperviscosity's preconditioners were last made from, and factors each
with SuperLU under three orderings and with a dense Cholesky, timing a factorisation and a
solve with one and two right-hand sides (one BLAS thread, as the runs use).

    python benchmarks/factor_fill.py [--steps 300]
"""

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=300)
    args = ap.parse_args()

    import scipy.linalg as sl
    import scipy.sparse as sp
    import scipy.sparse.linalg as spla
    from helpers import compose_cfg

    from taichi_sph2 import runtime
    from taichi_sph2.config.build import build_spec
    from taichi_sph2.simulation.runner import build

    spec, rt = build_spec(compose_cfg([f"scene.t_end={args.steps * 1e-3}"]))
    runtime.init(rt)
    sc, state, pipe, ctx = build(spec)
    for step in range(args.steps):
        ctx.t, ctx.step = step * ctx.dt, step
        ctx.records, ctx.is_sample_step, ctx.step_perm = {}, False, None
        pipe.run(state, ctx)
    for e in pipe.effects:
        f = getattr(e, "factor", None)
        if f is None or f.matrix is None:
            continue
        A = sp.csc_matrix(f.matrix)
        n = A.shape[0]
        print(f"{e.name}: N = {n}, {A.nnz / n:.0f} non-zeros per row, dense {n * n}")
        b = np.random.default_rng(0).standard_normal((n, 2))
        for order in ("MMD_AT_PLUS_A", "COLAMD", "MMD_ATA"):
            t0 = time.perf_counter()
            lu = spla.splu(A, permc_spec=order, diag_pivot_thresh=0.0,
                           options={"SymmetricMode": True})
            tf = time.perf_counter() - t0
            t2 = _time(lambda: lu.solve(b))
            t1 = _time(lambda: lu.solve(b[:, 0].copy()))
            print(f"  SuperLU {order}: factor {tf * 1e3:.1f} ms, L+U {lu.L.nnz + lu.U.nnz}, "
                  f"solve {t1 * 1e3:.2f} ms (2 right-hand sides {t2 * 1e3:.2f} ms)")
        t0 = time.perf_counter()
        c = sl.cho_factor(A.toarray())
        tf = time.perf_counter() - t0
        print(f"  dense Cholesky: factor {tf * 1e3:.1f} ms, solve of 2 right-hand sides "
              f"{_time(lambda: sl.cho_solve(c, b)) * 1e3:.2f} ms")


def _time(f, n=50) -> float:
    t0 = time.perf_counter()
    for _ in range(n):
        f()
    return (time.perf_counter() - t0) / n


if __name__ == "__main__":
    main()
