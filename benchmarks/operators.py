"""Operator throughput: neighbours + geometry + regularized solve + one field, 2D and 3D.

    python benchmarks/operators.py [--sizes 1600 10000 40000 160000] [--repeat 5]

Reports, per N: microseconds per particle (median of --repeat after one warm-up call, so
compilation is excluded), pair interactions per second, a roofline fraction (flops per pair
counted from the kernels' arithmetic, times pairs, over time, against this machine's f64 peak
measured with a NumPy matmul in the same run), and the ratio to the vectorised NumPy
reference of the same operator (dense all-pairs, so only at N <= 2500).
"""

import argparse
import json
import platform
import time

import numpy as np

import taichi_sph2
from taichi_sph2 import runtime
from taichi_sph2.operators.reference import reference_operators
from taichi_sph2.particles.domain import Domain
from taichi_sph2.particles.lattice import perturbed_lattice

# flops per neighbour pair, counted from operators/sph2.py (2D / 3D): geometry pass 1 (r_ij,
# min image, kernel gradient, A update) ~40/60, pass 2 (grad~w, s, G, omega, S, T updates)
# ~75/260, field pass 1 (g1 and the SUM Laplacian) ~35/45, field pass 2 (e, omega, y) ~35/60;
# neighbour query ~12/16. Per particle: the d x d and n x n solves and two Jacobi
# eigen-decompositions (~2e3 / 2e4 flops) are amortised over ~20 / ~56 pairs.
FLOPS_PER_PAIR = {2: 40 + 75 + 35 + 35 + 12, 3: 60 + 260 + 45 + 60 + 16}
FLOPS_PER_PARTICLE = {2: 2.0e3, 3: 2.0e4}


def peak_f64_gflops(n=1500, repeat=5) -> float:
    a = np.random.default_rng(0).normal(size=(n, n))
    best = np.inf
    for _ in range(repeat):
        t = time.perf_counter()
        a @ a
        best = min(best, time.perf_counter() - t)
    return 2 * n**3 / best / 1e9


def layout(dim, N, eps=0.3, seed=0):
    n = int(round(N ** (1 / dim)))
    dx = 1.0 / n
    x = Domain.from_box(dim, [1.0] * dim).wrap(perturbed_lattice([n] * dim, dx, eps, seed=seed))
    phi = np.sin(2 * np.pi * x[:, 0]) * np.cos(2 * np.pi * x[:, 1])
    return x, phi, np.full(len(x), dx**dim), 1.2 * dx


# the paper's memoryless lambda: every step pays for it (the default rule, kalman, costs the
# same per evaluation and starts from the full inverse on a single call)
REG, REG_OPTIONS = "adaptive", {"rule": "paper"}


def bench(dim, N, repeat, reg=REG, opts=REG_OPTIONS):
    x, phi, V, h = layout(dim, N)
    box = [1.0] * dim
    res = taichi_sph2.evaluate_operators(x, phi, V, h, box=box, regularizer=reg,
                                         regularizer_options=opts)  # warm-up
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        res = taichi_sph2.evaluate_operators(x, phi, V, h, box=box, regularizer=reg,
                                             regularizer_options=opts)
        times.append(time.perf_counter() - t)
    wall = float(np.median(times))
    pairs = int(res.n_neighbors.sum())
    flops = pairs * FLOPS_PER_PAIR[dim] + len(x) * FLOPS_PER_PARTICLE[dim]
    label = reg + "".join(f"({k}={v})" for k, v in opts.items())
    row = dict(dim=dim, N=len(x), regularizer=label, wall_s=wall, us_per_particle=1e6 * wall / len(x),
               pairs=pairs, pairs_per_s=pairs / wall, gflops=flops / wall / 1e9)
    if len(x) <= 2500:
        t = time.perf_counter()
        reference_operators(x, phi, V, h, Domain.from_box(dim, box))
        row["numpy_reference_s"] = time.perf_counter() - t
        row["speedup_vs_numpy"] = row["numpy_reference_s"] / wall
    return row


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--sizes", type=int, nargs="+", default=[1600, 10000, 40000, 160000])
    ap.add_argument("--sizes3d", type=int, nargs="+", default=[1728, 27000])
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--arch", default="cpu")
    ap.add_argument("--json", default=None)
    args = ap.parse_args()
    runtime.init(arch=args.arch)
    peak = peak_f64_gflops()
    rows = [bench(2, N, args.repeat) for N in args.sizes] + [bench(3, N, args.repeat) for N in args.sizes3d]
    for r in rows:
        r["roofline_fraction"] = r["gflops"] / peak
    print(f"# {platform.node()} {platform.processor() or platform.machine()}, arch={args.arch}, "
          f"{time.strftime('%Y-%m-%d %H:%M')}, NumPy matmul f64 peak {peak:.1f} GFLOP/s")
    print("| d | N | us/particle | pairs/s | GFLOP/s | roofline | NumPy ref (s) | speed-up |")
    print("|---|---|---|---|---|---|---|---|")
    for r in rows:
        ref = f"{r['numpy_reference_s']:.3f}" if "numpy_reference_s" in r else "-"
        sp = f"{r['speedup_vs_numpy']:.0f}x" if "speedup_vs_numpy" in r else "-"
        print(f"| {r['dim']} | {r['N']} | {r['us_per_particle']:.2f} | {r['pairs_per_s']:.3g} | "
              f"{r['gflops']:.2f} | {r['roofline_fraction']:.3f} | {ref} | {sp} |")
    small = [r for r in rows if r["dim"] == 2]
    if len(small) >= 2:
        Ns = np.array([r["N"] for r in small], float)
        us = np.array([r["us_per_particle"] for r in small])
        slope = np.polyfit(np.log(Ns), np.log(us * Ns), 1)[0]
        by_n = {r["N"]: r["us_per_particle"] for r in small}
        ratio = by_n.get(160000, np.nan) / by_n.get(10000, np.nan)
        print(f"\nscaling: wall ~ N^{slope:.3f} (2D); per-particle cost at 160k / at 10k = {ratio:.2f}")
    if args.json:
        with open(args.json, "w") as fh:
            json.dump({"peak_gflops": peak, "rows": rows}, fh, indent=2)


if __name__ == "__main__":
    main()
