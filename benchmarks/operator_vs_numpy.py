"""The SPH(2) operator evaluation against its sparse NumPy/SciPy reference, side by side in
one run (issue #17; BENCHMARKS.md §13).

    python benchmarks/operator_vs_numpy.py [--sizes 1600 10000 40000 160000] [--repeat 5]

Both compute, from the positions: the neighbour pairs within 2h, the geometry (A_i, L_i, G_i,
M_i), the moment-matrix solve, and the first and second derivatives of one field. Ours: the
operator service as a run uses it (``Operators.update`` + ``apply``, one object reused, the
kappa diagnostics off as on a run's non-sample steps), at 1 and 2 Taichi threads. The
reference: ``taichi_sph2.operators.reference.sparse_reference_operators`` (SciPy's k-d tree,
vectorised pair arrays, sparse row sums; NumPy single-threaded). The regularizer is ``none``
for the ratio, so both evaluate the same operator, and the run checks that they agree (max
relative difference of the gradient and the Laplacian); the paper's ``adaptive`` rule is timed
beside it. The layout: a periodic unit square lattice with 30 % jitter, h = 1.2 dx.
Times: median of ``--repeat`` calls after one warm-up call (ours; compilation excluded), best
of 3 (the reference). Prints a markdown table with the date, machine and load average.
"""

import argparse
import os
import platform
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
sys.path.insert(0, str(Path(__file__).resolve().parent))
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

from operators import layout  # noqa: E402

from taichi_sph2 import runtime  # noqa: E402
from taichi_sph2.operators.reference import sparse_reference_operators  # noqa: E402
from taichi_sph2.operators.service import Operators  # noqa: E402
from taichi_sph2.particles.domain import Domain  # noqa: E402


def ours(x, phi, V, h, dx, regularizer, options, repeat):
    """Median seconds of one evaluation and its result."""
    ops = Operators(2, "wendland_c2", regularizer, options, h, dx, Domain.from_box(2, [1.0, 1.0]))
    ops.update(x, V, diagnostics=False)
    out = ops.apply(phi)  # warm-up: compiles
    ts = []
    for _ in range(repeat):
        t = time.perf_counter()
        ops.update(x, V, diagnostics=False)
        out = ops.apply(phi)
        ts.append(time.perf_counter() - t)
    return float(np.median(ts)), out


def reference(x, phi, V, h):
    best, res = np.inf, None
    for _ in range(3):
        t = time.perf_counter()
        res = sparse_reference_operators(x, phi, V, h, Domain.from_box(2, [1.0, 1.0]))
        best = min(best, time.perf_counter() - t)
    return best, res


def rel(a, b) -> float:
    return float(np.abs(a - b).max() / np.abs(b).max())


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[1600, 10000, 40000, 160000])
    ap.add_argument("--threads", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--repeat", type=int, default=5)
    a = ap.parse_args(argv)
    load0 = os.getloadavg()
    layouts = {N: layout(2, N) for N in a.sizes}
    ref = {N: reference(*layouts[N]) for N in a.sizes}
    rows = {N: {"ref_us": 1e6 * ref[N][0] / N} for N in a.sizes}
    for th in a.threads:
        runtime.init(arch="cpu", cpu_max_num_threads=th)
        for N in a.sizes:
            x, phi, V, h = layouts[N]
            dx = 1.0 / round(N ** 0.5)
            t, out = ours(x, phi, V, h, dx, "none", None, a.repeat)
            ta, _ = ours(x, phi, V, h, dx, "adaptive", {"rule": "paper"}, a.repeat)
            r = ref[N][1]
            rows[N][th] = dict(us=1e6 * t / N, us_adaptive=1e6 * ta / N,
                               d_grad=rel(out["g2"][:, 0], r["g2"][:, :, 0]),
                               d_lap=rel(out["lap"][:, 0], r["lap"][:, 0]))
    load1 = os.getloadavg()
    print(f"# {time.strftime('%Y-%m-%d %H:%M')} on {platform.node()} ({platform.machine()}, "
          f"{os.cpu_count()} cores), load average before {load0[0]:.2f}, after {load1[0]:.2f}\n")
    head = "| N | sparse NumPy ref us/particle |"
    for th in a.threads:
        head += (f" ours, {th} thread{'s' * (th > 1)}: us/particle | ratio |"
                 f" `adaptive` us/particle |")
    print(head + " max rel. diff grad / lap |")
    print("|---" * (2 + 3 * len(a.threads) + 1) + "|")
    for N in a.sizes:
        line = f"| {N} | {rows[N]['ref_us']:.2f} |"
        for th in a.threads:
            o = rows[N][th]
            line += f" {o['us']:.2f} | {rows[N]['ref_us'] / o['us']:.1f}x | {o['us_adaptive']:.2f} |"
        o = rows[N][a.threads[-1]]
        print(line + f" {o['d_grad']:.1e} / {o['d_lap']:.1e} |")
    if 10000 in a.sizes and 160000 in a.sizes:
        for th in a.threads:
            print(f"\nscaling, {th} thread(s): us/particle at 160k / at 10k = "
                  f"{rows[160000][th]['us'] / rows[10000][th]['us']:.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
