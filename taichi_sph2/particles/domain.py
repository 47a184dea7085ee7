"""Open or periodic box per axis, minimum-image displacement and wrap.

Convention (docs/operators.md §1.1): relative vectors are ``r_ij = r_j - r_i``. On a periodic axis of
length ``L`` the minimum image is ``d - L * round(d / L)``. The box is encoded as a length-3
array ``box`` of periodic lengths, ``0`` for an open axis (unused entries are 0), and is always
passed to kernels as an argument, never baked in.
"""


from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import taichi as ti


@dataclass(frozen=True)
class Domain:
    """A box with per-axis periodicity.

    ``lower``/``length`` describe the periodic cell; open axes have ``periodic[a] = False``
    (their ``length`` is ignored for wrapping).
    """

    dim: int
    lower: tuple[float, ...]
    length: tuple[float, ...]
    periodic: tuple[bool, ...]

    @staticmethod
    def from_box(dim: int, box: Sequence[float | None] | None) -> "Domain":
        """Build from the API's ``box`` (None: open; else per-axis periodic length or None)."""
        if box is None:
            return Domain(dim, (0.0,) * dim, (0.0,) * dim, (False,) * dim)
        box = list(box)
        if len(box) != dim:
            raise ValueError(f"box has {len(box)} entries but positions have d={dim}")
        lengths, periodic = [], []
        for a, L in enumerate(box):
            if L is None:
                lengths.append(0.0)
                periodic.append(False)
                continue
            L = float(L)
            if not np.isfinite(L) or L <= 0.0:
                raise ValueError(f"box[{a}]={L} must be a positive finite length or None")
            lengths.append(L)
            periodic.append(True)
        return Domain(dim, (0.0,) * dim, tuple(lengths), tuple(periodic))

    def box_array(self) -> np.ndarray:
        """Periodic lengths padded to 3 entries, 0 for open axes (kernel argument)."""
        out = np.zeros(3)
        for a in range(self.dim):
            if self.periodic[a]:
                out[a] = self.length[a]
        return out

    def wrap(self, positions: np.ndarray) -> np.ndarray:
        """Map positions into ``[lower, lower + L)`` on periodic axes (a copy)."""
        x = np.array(positions, dtype=np.float64, copy=True)
        for a in range(self.dim):
            if self.periodic[a]:
                lo, L = self.lower[a], self.length[a]
                x[:, a] = lo + np.mod(x[:, a] - lo, L)
                x[:, a] = np.where(x[:, a] >= lo + L, lo, x[:, a])  # mod round-off at L
        return x

    def min_image_np(self, d: np.ndarray) -> np.ndarray:
        """Minimum-image displacement for ``d[..., dim]`` (NumPy; tests and references)."""
        d = np.array(d, dtype=np.float64, copy=True)
        for a in range(self.dim):
            if self.periodic[a]:
                L = self.length[a]
                d[..., a] -= L * np.round(d[..., a] / L)
        return d


@ti.func
def min_image(d: ti.template(), box: ti.template()):
    """Minimum-image displacement of vector ``d`` for periodic lengths ``box`` (0 = open)."""
    out = d
    for a in ti.static(range(d.n)):
        L = box[a]
        if L > 0.0:
            # 1/L is loop-invariant in a neighbour loop (hoisted): a product, not a division
            # per pair; floor(q + 1/2) is one instruction where round() is a library call, and
            # both differ from round(d/L) only at |d| = L/2, far outside any support
            out[a] = d[a] - L * ti.floor(d[a] * (1.0 / L) + 0.5)
    return out
