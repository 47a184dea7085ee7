"""Does the memory order of the particles matter? (issue #8: cache-friendly ordering)

    python benchmarks/ordering.py [--sizes 40000 160000] [--repeat 5]

The same disordered 2D layout (eps = 0.3) in three orders -- the lattice's row-major order
(what a scene starts with), a random permutation (the worst a long run can drift to), and
sorted by neighbour-search cell (what a periodic re-sort would restore) -- through the full
SPH(2) evaluation (neighbours + geometry + solve + one field). Reports microseconds per
particle (median of --repeat after a warm-up call) and the ratio to the row-major order,
all measured in this one run.
"""

import argparse
import platform
import time

import numpy as np

import taichi_sph2
from taichi_sph2 import runtime
from taichi_sph2.particles.domain import Domain
from taichi_sph2.particles.lattice import perturbed_lattice


def cell_order(x, cell):
    """Permutation that sorts particles by (cell row, cell column) of a grid of size ``cell``."""
    c = np.floor(x / cell).astype(np.int64)
    return np.lexsort((c[:, 1], c[:, 0]))


def timed(x, phi, V, h, repeat):
    kw = dict(box=[1.0, 1.0], regularizer="none")
    taichi_sph2.evaluate_operators(x, phi, V, h, **kw)  # warm-up (compile, capacity)
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        taichi_sph2.evaluate_operators(x, phi, V, h, **kw)
        times.append(time.perf_counter() - t)
    return float(np.median(times))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--sizes", type=int, nargs="+", default=[40000, 160000])
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args()
    runtime.init(arch="cpu")
    print(f"# {platform.node()} {platform.machine()}, {time.strftime('%Y-%m-%d %H:%M')}, "
          "regularizer=none, eps=0.3")
    print("| N | order | us/particle | ratio to row-major |")
    print("|---|---|---|---|")
    for N in args.sizes:
        n = int(round(np.sqrt(N)))
        dx = 1.0 / n
        x = Domain.from_box(2, [1.0, 1.0]).wrap(perturbed_lattice([n, n], dx, 0.3, seed=0))
        h = 1.2 * dx
        V = np.full(len(x), dx * dx)
        perms = {"row-major (lattice)": np.arange(len(x)),
                 "random permutation": np.random.default_rng(0).permutation(len(x)),
                 "sorted by cell": cell_order(x, 2 * h)}
        base = None
        for name, p in perms.items():
            xp = np.ascontiguousarray(x[p])
            phi = np.sin(2 * np.pi * xp[:, 0]) * np.cos(2 * np.pi * xp[:, 1])
            us = 1e6 * timed(xp, phi, V, h, args.repeat) / len(x)
            base = us if base is None else base
            print(f"| {len(x)} | {name} | {us:.2f} | {us / base:.2f} |")


if __name__ == "__main__":
    main()
