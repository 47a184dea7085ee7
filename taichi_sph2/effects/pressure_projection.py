"""``pressure_projection``: the pressure Poisson equation on the SPH(2) Laplacian
(docs/isph.md §4):

    <lap p^{n+1}>_(2),i = rho / dt <div u*>_(2),i        (gamma_r = 0 for the periodic TG)

``<lap p>_i = sum_j a_ij (p_j - p_i)`` is applied matrix-free; the system is non-symmetric on
disordered sets, so it is solved by Jacobi-preconditioned BiCGSTAB (tolerance and iteration
limit from config). Periodic null space: the left null vector of a non-symmetric K is not the
constant, so instead of subtracting the mean of the right-hand side one particle is pinned
(``p_pin = 0``; row replaced by the identity) and the mean is removed afterwards. The
convergence of every solve is recorded (iterations, residual, converged).
"""

import numpy as np

from taichi_sph2.effects import register
from taichi_sph2.effects.base import Effect
from taichi_sph2.linalg.bicgstab import bicgstab


WARM_STARTS = ("extrapolate", "previous", "none")


@register
class PressureProjection(Effect):
    name = "pressure_projection"
    reads = ("u_star", "layout")
    writes = ("p", "div_u_star")
    needs_operators = True

    def __init__(self, rho: float = 1.0, rtol: float = 1e-8, maxiter: int = 500, pin: int = 0,
                 warm_start: str = "extrapolate", divergence: str = "sph2", null_space: str = "lagrange",
                 atol: float = 1e-9, clip_negative: bool = False, laplacian: str = "sph2"):
        if laplacian not in ("sph2", "classical"):
            raise ValueError(f"effects.pressure_projection.laplacian={laplacian!r} is not one of ('sph2', 'classical')")
        self.laplacian = laplacian
        self.clip_negative = bool(clip_negative)
        self.atol = float(atol)  # absolute floor on ||r|| (rhs units rho/dt * div)
        if null_space not in ("lagrange", "pin"):
            raise ValueError(f"effects.pressure_projection.null_space={null_space!r} is not one of ('lagrange', 'pin')")
        self.null_space = null_space
        if divergence not in ("sph1", "sph2"):
            raise ValueError(f"effects.pressure_projection.divergence={divergence!r} is not one of ('sph1', 'sph2')")
        self.g = "g2" if divergence == "sph2" else "g1"
        if not (rho > 0 and 0 < rtol < 1 and maxiter >= 1):  # noqa: SIM102
            raise ValueError("effects.pressure_projection: need rho > 0, 0 < rtol < 1, maxiter >= 1")
        self.rho, self.rtol, self.maxiter, self.pin = float(rho), float(rtol), int(maxiter), int(pin)
        if warm_start not in WARM_STARTS:
            raise ValueError(f"effects.pressure_projection.warm_start={warm_start!r} is not one of {WARM_STARTS}")
        self.warm_start = warm_start
        self._p_prev = None  # p^{n-1}, for the linear extrapolation of the initial guess

    def permute(self, perm):
        if self._p_prev is not None:
            self._p_prev = self._p_prev[perm]

    def apply(self, state, ctx):
        ops = ctx.ops
        us = state["u_star"]
        out = ops.apply(us, group="u_star")
        div = np.einsum("ikk->i", out[self.g])  # sum_a [<grad u*_a>(2)]_a
        state["div_u_star"][:] = div
        rhs = self.rho / ctx.dt * div
        a, diag = ops.laplacian_matrix(self.clip_negative, self.laplacian)
        ctx.records["ppe_negative_coefficients"] = int(np.count_nonzero(a < 0.0))
        d = diag.copy()
        d[np.abs(d) < 1e-300] = 1.0
        guess = self._initial_guess(state["p"])
        if self.null_space == "pin":
            rhs[self.pin] = 0.0
            d[self.pin] = 1.0

            def matvec(p):
                return ops.laplacian_apply(p, pin=self.pin)

            x0 = None if guess is None else guess - guess[self.pin]
            precond = lambda r: r / d  # noqa: E731
        else:
            V = state["V"]
            scale = float(np.mean(np.abs(diag)))  # balances the border row with K's rows
            w = V / V.sum() * scale
            n = len(rhs)

            lap = ops.laplacian_apply

            def matvec(z):
                out = np.empty_like(z)
                out[:n] = lap(z[:n]) + z[n]
                out[n] = w @ z[:n]
                return out

            rhs = np.append(rhs, 0.0)
            x0 = None if guess is None else np.append(guess - guess.mean(), 0.0)
            dd = np.append(d, scale)
            precond = lambda r: r / dd  # noqa: E731
        z, info = bicgstab(matvec, rhs, x0=x0, precond=precond, rtol=self.rtol,
                           maxiter=self.maxiter, atol=self.atol)
        p = z[: len(state["p"])]
        self._p_prev = state["p"].copy()
        state["p"][:] = p - p.mean()
        ctx.records.update(ppe_iterations=info.iterations, ppe_residual=info.residual,
                           ppe_converged=info.converged)

    def _initial_guess(self, p_n):
        """Krylov initial guess: ``2 p^n - p^{n-1}`` (``extrapolate``, default: pressure is
        smooth in time, so this removes the O(dt) part of the initial residual), ``p^n``
        (``previous``) or zero (``none``). Values are per particle (Lagrangian)."""
        if self.warm_start == "none":
            return None
        if self.warm_start == "extrapolate" and self._p_prev is not None:
            return 2.0 * p_n - self._p_prev
        return p_n
