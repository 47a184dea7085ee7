"""Initial particle layouts (NumPy): square/cubic lattices and seeded perturbed lattices."""

from __future__ import annotations

import numpy as np


def lattice(n_per_axis, dx: float, lower=None) -> np.ndarray:
    """Cell-centred lattice ``x = lower + (i + 1/2) dx`` with ``n_per_axis`` points per axis."""
    n_per_axis = [int(n) for n in np.atleast_1d(n_per_axis)]
    dim = len(n_per_axis)
    lower = np.zeros(dim) if lower is None else np.asarray(lower, dtype=np.float64)
    axes = [lower[a] + (np.arange(n) + 0.5) * dx for a, n in enumerate(n_per_axis)]
    grids = np.meshgrid(*axes, indexing="ij")
    return np.stack([g.ravel() for g in grids], axis=1)


def perturbed_lattice(n_per_axis, dx: float, eps: float, seed: int = 0, lower=None) -> np.ndarray:
    """Lattice perturbed by ``eps * dx * xi`` with ``xi ~ U[-1/2, 1/2]^d`` (docs/metrics.md §3.1)."""
    x = lattice(n_per_axis, dx, lower)
    rng = np.random.default_rng(seed)
    return x + eps * dx * rng.uniform(-0.5, 0.5, size=x.shape)
