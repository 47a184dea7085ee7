"""Preconditioned BiCGSTAB (van der Vorst 1992) for the non-symmetric SPH(2) pressure matrix
(docs/isph.md §4.3). Matrix-free: ``matvec`` is one pass over the particle pairs. NumPy vectors;
the history of relative residuals is returned for the per-step convergence record.

Dot products use ``np.einsum`` rather than BLAS: a threaded OpenBLAS ``ddot`` competing with
Taichi's own thread pool made the solve 6x slower on a 2-core machine (BENCHMARKS.md)."""

from dataclasses import dataclass, field

import numpy as np


def _dot(a, b) -> float:
    return float(np.einsum("i,i->", a, b))


def _norm(a) -> float:
    return float(np.sqrt(np.einsum("i,i->", a, a)))


@dataclass
class SolveInfo:
    converged: bool
    iterations: int
    residual: float  # final ||b - A x|| / ||b||
    history: list = field(default_factory=list)
    breakdown: str = ""


def bicgstab(matvec, b, x0=None, precond=None, rtol=1e-8, maxiter=500, atol=0.0) -> tuple:
    """Solve ``A x = b`` to ``||r|| <= max(rtol ||b||, atol)``; ``precond(r)`` applies M^-1
    (e.g. Jacobi: ``r / diag``). ``residual`` in the returned info is ``||r|| / ||b||``."""
    M = precond or (lambda r: r)
    x = np.zeros_like(b) if x0 is None else x0.copy()
    r = b - matvec(x)
    bnorm = float(_norm(b))
    if bnorm == 0.0:
        return np.zeros_like(b), SolveInfo(True, 0, 0.0, [0.0])
    rtol = max(rtol, atol / bnorm)
    hist = [float(_norm(r)) / bnorm]
    if hist[-1] <= rtol:
        return x, SolveInfo(True, 0, hist[-1], hist)
    r_hat = r.copy()
    rho_old = alpha = omega = 1.0
    v = np.zeros_like(b)
    p = np.zeros_like(b)
    for it in range(1, maxiter + 1):
        rho = _dot(r_hat, r)
        if rho == 0.0:
            return x, SolveInfo(False, it, hist[-1], hist, "rho = 0")
        beta = (rho / rho_old) * (alpha / omega)
        p = r + beta * (p - omega * v)
        p_hat = M(p)
        v = matvec(p_hat)
        den = _dot(r_hat, v)
        if den == 0.0:
            return x, SolveInfo(False, it, hist[-1], hist, "r_hat . v = 0")
        alpha = rho / den
        s = r - alpha * v
        if _norm(s) / bnorm <= rtol:
            x = x + alpha * p_hat
            hist.append(float(_norm(s)) / bnorm)
            return x, SolveInfo(True, it, hist[-1], hist)
        s_hat = M(s)
        t = matvec(s_hat)
        tt = _dot(t, t)
        omega = _dot(t, s) / tt if tt > 0 else 0.0
        x = x + alpha * p_hat + omega * s_hat
        r = s - omega * t
        hist.append(float(_norm(r)) / bnorm)
        if not np.isfinite(hist[-1]):
            return x, SolveInfo(False, it, hist[-1], hist, "non-finite residual")
        if hist[-1] <= rtol:
            return x, SolveInfo(True, it, hist[-1], hist)
        if omega == 0.0:
            return x, SolveInfo(False, it, hist[-1], hist, "omega = 0")
        rho_old = rho
    return x, SolveInfo(False, maxiter, hist[-1], hist, "maxiter")
