"""Taylor-Green vortex, exact solution (docs/metrics.md §1; classical).

``F(t) = exp(-2 nu k^2 t)``;
``u = -U cos kx sin ky F``, ``v = U sin kx cos ky F``, ``p = -rho U^2 / 4 (cos 2kx + cos 2ky) F^2``.
The seed's "grad v_x" is the gradient of the x-velocity u.
"""

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class TaylorGreen:
    U: float = 1.0
    nu: float = 1e-3
    k: float = np.pi
    rho: float = 1.0
    #: metrics this solution supports (docs/metrics.md §4): operator errors of u, flow errors
    metrics = ("operators", "flow")

    def F(self, t):
        return np.exp(-2.0 * self.nu * self.k**2 * t)

    def velocity(self, x, t):
        k, F = self.k, self.F(t)
        u = -self.U * np.cos(k * x[:, 0]) * np.sin(k * x[:, 1]) * F
        v = self.U * np.sin(k * x[:, 0]) * np.cos(k * x[:, 1]) * F
        return np.stack([u, v], axis=1)

    def pressure(self, x, t):
        k = self.k
        return -self.rho * self.U**2 / 4 * (np.cos(2 * k * x[:, 0]) + np.cos(2 * k * x[:, 1])) * self.F(t) ** 2

    def grad_p(self, x, t):
        """``rho U^2 k / 2 (sin 2kx, sin 2ky) F^2``."""
        k, F2 = self.k, self.F(t) ** 2
        return 0.5 * self.rho * self.U**2 * k * np.stack(
            [np.sin(2 * k * x[:, 0]), np.sin(2 * k * x[:, 1])], axis=1) * F2

    def umax(self, t):
        """max |u| = U F."""
        return self.U * self.F(t)

    def grad_u(self, x, t):
        """Gradient of the x-velocity u: (du/dx, du/dy)."""
        k, F, U = self.k, self.F(t), self.U
        return np.stack([U * k * np.sin(k * x[:, 0]) * np.sin(k * x[:, 1]) * F,
                         -U * k * np.cos(k * x[:, 0]) * np.cos(k * x[:, 1]) * F], axis=1)

    def x_u(self, x, t):
        """Unknowns of u in the SPH(2) ordering: (u_xx, u_yy, 2 u_xy)."""
        k, F, U = self.k, self.F(t), self.U
        u = self.velocity(x, t)[:, 0]
        return np.stack([-k * k * u, -k * k * u,
                         2 * U * k * k * np.sin(k * x[:, 0]) * np.cos(k * x[:, 1]) * F], axis=1)

    def laplacian_u(self, x, t):
        return -2.0 * self.k**2 * self.velocity(x, t)[:, 0]

    def kinetic_energy(self, t, area=4.0):
        """E(t) = E(0) exp(-4 nu k^2 t) with E(0) = U^2 area / 4 (mean of (u^2+v^2)/2 = U^2/4)."""
        return 0.25 * self.U**2 * area * np.exp(-4.0 * self.nu * self.k**2 * t)
