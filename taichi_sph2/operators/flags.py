"""Re-export of :mod:`taichi_sph2.flags` (the flags live below operators and regularizers)."""

from taichi_sph2.flags import A_SINGULAR, FEW_NEIGHBORS, M_SINGULAR, NAMES, SINGULAR_TOL

__all__ = ["A_SINGULAR", "FEW_NEIGHBORS", "M_SINGULAR", "NAMES", "SINGULAR_TOL"]
