"""Re-export of :mod:`taichi_sph2.monomials` (below operators and regularizers)."""

from taichi_sph2.monomials import (PAIRS, frobenius_weight, hessian_to_x, monomials, n_unknowns,
                                   trace_selector, x_to_hessian)

__all__ = ["PAIRS", "frobenius_weight", "hessian_to_x", "monomials", "n_unknowns",
           "trace_selector", "x_to_hessian"]
