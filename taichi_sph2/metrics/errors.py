"""Operator error metrics of docs/metrics.md §4 (the paper gives no exact definitions: all are reported).

Relative L2 over particles: ``ERR = sqrt(sum_i |a_i - b_i|^2 / sum_i |b_i|^2)``; per-particle
errors normalised by the field's scale (``U k F`` for gradients, ``2 U k^2 F`` for the
Laplacian) give L_inf and the 50/95/99 % percentiles.
"""

import numpy as np


def rel_l2(a, b) -> float:
    a, b = np.asarray(a), np.asarray(b)
    den = np.sum(b**2)
    return float(np.sqrt(np.sum((a - b) ** 2) / den)) if den > 0 else float("nan")


def per_particle(a, b, scale) -> np.ndarray:
    diff = np.asarray(a) - np.asarray(b)
    return (np.linalg.norm(diff, axis=1) if diff.ndim == 2 else np.abs(diff)) / scale


def summary(prefix: str, e: np.ndarray) -> dict:
    return {
        f"{prefix}_linf": float(np.max(e)),
        f"{prefix}_p50": float(np.percentile(e, 50)),
        f"{prefix}_p95": float(np.percentile(e, 95)),
        f"{prefix}_p99": float(np.percentile(e, 99)),
    }
