"""A-priori limits on the smoothing length, checked before any work (docs/operators.md §3.5):

* enough neighbours: SPH(2) in d dimensions solves for ``d + d(d+1)/2`` unknowns per particle
  (the gradient and the Hessian: 5 in 2D, 9 in 3D), so the lattice of spacing dx must hold at
  least that many points strictly inside the support radius (a run asks for twice as many);
* enough memory: the neighbour lists (``N x neighbours x bytes per entry``) and the dense
  lattice computation of ``H0`` (``P^2`` pairs for a ``P``-point lattice) must fit in RAM.

NumPy only (no Taichi).
"""

import math
import os

import numpy as np

from taichi_sph2.monomials import n_unknowns

_BRUTE_MAX = 40  # radius (in dx) up to which lattice points are counted exactly


def sph2_unknowns(dim: int) -> int:
    """``d + d(d+1)/2``: gradient plus Hessian unknowns (5 in 2D, 9 in 3D)."""
    return dim + n_unknowns(dim)


def _lattice_norms2(dim: int, r: float) -> np.ndarray:
    m = int(math.floor(r))
    ax = np.arange(-m, m + 1)
    grids = np.meshgrid(*([ax] * dim), indexing="ij")
    n2 = sum(g.astype(np.int64) ** 2 for g in grids).ravel()
    return n2[n2 > 0]


def lattice_neighbors(dim: int, r_over_dx: float) -> int:
    """Points of the unit lattice strictly inside the ball of radius ``r_over_dx`` (not the
    centre); the ball volume beyond ``_BRUTE_MAX`` (only used for memory estimates there)."""
    r = float(r_over_dx)
    if r > _BRUTE_MAX:
        return int(math.pi ** (dim / 2) / math.gamma(dim / 2 + 1) * r**dim)
    return int(np.count_nonzero(_lattice_norms2(dim, r) < r * r * (1.0 - 1e-12)))


def min_r_over_dx(dim: int, need: int) -> float:
    """The radius (in dx) a ball must exceed to hold ``need`` lattice points (not the centre)."""
    n2 = np.sort(_lattice_norms2(dim, 8.0))
    return float(math.sqrt(n2[need - 1]))


def memory_estimate(dim: int, n_particles: int, r_over_dx: float, capacity: int | None = None,
                    lattice_h0: bool = True) -> tuple[float, str]:
    """Peak bytes (and what dominates) of one layout: neighbour lists ``nbr`` (int32), the
    corrected gradients (d f64) and two per-pair f64 buffers, grown 1.25x on overflow; or the
    dense all-pairs lattice computation of ``H0`` (about ``3d + n + 6`` f64 per pair)."""
    k = min(max(n_particles - 1, 0), lattice_neighbors(dim, r_over_dx))
    cap = max(int(1.25 * k) + 1, capacity or 0)
    lists = float(n_particles) * cap * (4 + 8 * dim + 16)
    h0 = 0.0
    if lattice_h0:
        P = float(math.ceil(2.0 * r_over_dx) + 1) ** dim
        h0 = P * P * 8.0 * (3 * dim + n_unknowns(dim) + 6)
    return (lists, "neighbour lists") if lists >= h0 else (h0, "lattice H0 (dense all-pairs)")


def physical_memory() -> float | None:
    """Bytes of RAM (``os.sysconf``), None where unknown."""
    try:
        return float(os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE"))
    except (ValueError, OSError, AttributeError):
        return None


def check_support(dim: int, support_factor: float, h_over_dx: float, n_particles: int, *,
                  name: str, need: int | None = None, capacity: int | None = None,
                  lattice_h0: bool = True, memory: float | None = None) -> None:
    """Raise ``ValueError`` naming ``name`` if ``h/dx`` gives fewer than ``need`` lattice
    neighbours (default: the SPH(2) unknowns) or more memory than the machine has."""
    n = sph2_unknowns(dim)
    need = n if need is None else need
    r = support_factor * h_over_dx
    got = lattice_neighbors(dim, r)
    if got < need:
        bound = min_r_over_dx(dim, need) / support_factor
        times = "the" if need == n else f"{need / n:g} x the"
        raise ValueError(
            f"{name}: h/dx={h_over_dx:g} gives {got} lattice neighbours inside the support "
            f"{support_factor:g}h, below the {need} required ({times} {n} SPH(2) unknowns in "
            f"{dim}D): use h/dx > {bound:.4g}")
    memory = physical_memory() if memory is None else memory
    if memory is None:
        return
    est, what = memory_estimate(dim, n_particles, r, capacity, lattice_h0)
    if est > memory:
        lo, hi = h_over_dx / 2.0 ** 20, h_over_dx  # largest h/dx that fits, by bisection
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if memory_estimate(dim, n_particles, support_factor * mid,
                                                  capacity, lattice_h0)[0] <= memory else (lo, mid)
        raise ValueError(
            f"{name}: h/dx={h_over_dx:g} needs about {est / 2**30:.3g} GiB for the {what} "
            f"({n_particles} particles) but the machine has {memory / 2**30:.3g} GiB: "
            f"use h/dx <= {lo:.4g}")
