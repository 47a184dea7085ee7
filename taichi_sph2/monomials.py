"""Quadratic monomials ``s(r)``, the unknown ordering of ``x`` and the trace selector ``c``.

docs/operators.md §1.3 (the paper's eqs. (1), (3)): 2D ``s = (r1^2, r2^2, r1 r2)``,
``x = (phi_11, phi_22, 2 phi_12)``; 3D ``s = (r1^2, r2^2, r3^2, r1 r2, r2 r3, r3 r1)``,
``x = (phi_11, phi_22, phi_33, 2 phi_12, 2 phi_23, 2 phi_31)``. Then ``r^T (grad grad phi) r =
s(r) . x`` and ``lap phi = c . x``. NumPy only (no Taichi), shared by the reference, the API,
the regularizers and the metrics (a leaf module below ``operators`` and ``regularizers``).
"""

import numpy as np

#: index pairs (a, b) of the entries of x, in order
PAIRS = {2: ((0, 0), (1, 1), (0, 1)), 3: ((0, 0), (1, 1), (2, 2), (0, 1), (1, 2), (2, 0))}


def n_unknowns(dim: int) -> int:
    """``n = d (d + 1) / 2``: 3 in 2D, 6 in 3D (the seed's "d" in eq. (9))."""
    return dim * (dim + 1) // 2


def trace_selector(dim: int) -> np.ndarray:
    """``c``: 1 on the diagonal entries of x, 0 on the mixed ones."""
    return np.array([1.0 if a == b else 0.0 for a, b in PAIRS[dim]])


def frobenius_weight(dim: int) -> np.ndarray:
    """``Gamma_F`` diagonal: 1 on diagonal entries, 1/2 on mixed ones (docs/regularizers.md §1.3)."""
    return np.array([1.0 if a == b else 0.5 for a, b in PAIRS[dim]])


def monomials(r: np.ndarray) -> np.ndarray:
    """``s(r)`` for ``r[..., d]`` -> ``[..., n]``."""
    dim = r.shape[-1]
    return np.stack([r[..., a] * r[..., b] for a, b in PAIRS[dim]], axis=-1)


def x_to_hessian(x: np.ndarray, dim: int) -> np.ndarray:
    """Unknowns ``x[..., n]`` -> symmetric Hessian ``[..., d, d]`` (mixed entries halved)."""
    H = np.zeros(x.shape[:-1] + (dim, dim))
    for m, (a, b) in enumerate(PAIRS[dim]):
        if a == b:
            H[..., a, a] = x[..., m]
        else:
            H[..., a, b] = H[..., b, a] = 0.5 * x[..., m]
    return H


def hessian_to_x(H: np.ndarray) -> np.ndarray:
    """Inverse of :func:`x_to_hessian`."""
    dim = H.shape[-1]
    return np.stack(
        [H[..., a, b] * (1.0 if a == b else 2.0) for a, b in PAIRS[dim]], axis=-1
    )
