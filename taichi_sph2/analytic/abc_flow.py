"""Arnold-Beltrami-Childress (ABC) flow, an exact decaying Navier-Stokes solution in 3D
(docs/metrics.md §1.4).

``F(t) = exp(-nu k^2 t)``;
``u = F (A sin kz + C cos ky, B sin kx + A cos kz, C sin ky + B cos kx)``,
``p = -rho |u|^2 / 2``. A Beltrami field (``curl u = k u``), so ``u . grad u = grad |u|^2 / 2``
and ``lap u = -k^2 u``: the momentum balance holds with this pressure. As for the
Taylor-Green vortex the operator metrics are those of the x-velocity ``u_x``.
"""

from dataclasses import dataclass, field

import numpy as np


def _max_speed(A, B, C, k) -> float:
    """max |u(x, 0)| over the periodic cell: a coarse grid, then a zoom about the best point."""
    L = 2 * np.pi / k
    g = (np.arange(48) + 0.5) * L / 48
    best, width = None, L
    pts = np.stack([a.ravel() for a in np.meshgrid(g, g, g, indexing="ij")], 1)
    for _ in range(40):
        s = np.linalg.norm(AbcFlow(A=A, B=B, C=C, k=k, nu=0.0).velocity(pts, 0.0), axis=1)
        best = pts[np.argmax(s)]
        width *= 0.25
        o = np.linspace(-width, width, 9)
        pts = best + np.stack([a.ravel() for a in np.meshgrid(o, o, o, indexing="ij")], 1)
    return float(s.max())


@dataclass(frozen=True)
class AbcFlow:
    A: float = 1.0
    B: float = 1.0
    C: float = 1.0
    k: float = np.pi
    nu: float = 1e-3
    rho: float = 1.0
    #: metrics this solution supports (docs/metrics.md §4): operator errors of u_x, flow errors
    metrics = ("operators", "flow")
    _umax: list = field(default_factory=list, init=False, repr=False, compare=False)

    @property
    def U(self):
        """Velocity scale (the CFL bound, the error normalisation): ``max |u(x, 0)|``."""
        return self.umax(0.0)

    def F(self, t):
        return np.exp(-self.nu * self.k**2 * t)

    def velocity(self, x, t):
        k, F, (A, B, C) = self.k, self.F(t), (self.A, self.B, self.C)
        X, Y, Z = k * x[:, 0], k * x[:, 1], k * x[:, 2]
        return F * np.stack([A * np.sin(Z) + C * np.cos(Y), B * np.sin(X) + A * np.cos(Z),
                             C * np.sin(Y) + B * np.cos(X)], axis=1)

    def pressure(self, x, t):
        return -0.5 * self.rho * np.sum(self.velocity(x, t) ** 2, axis=1)

    def grad_p(self, x, t):
        """``-rho (grad u)^T u = -rho (u . grad) u`` (Beltrami), by the analytic derivatives."""
        k, F, (A, B, C) = self.k, self.F(t), (self.A, self.B, self.C)
        u = self.velocity(x, t)
        X, Y, Z = k * x[:, 0], k * x[:, 1], k * x[:, 2]
        # d|u|^2/2 / dx_a = sum_b u_b du_b/dx_a
        dx_ = u[:, 1] * B * k * np.cos(X) * F - u[:, 2] * B * k * np.sin(X) * F
        dy_ = -u[:, 0] * C * k * np.sin(Y) * F + u[:, 2] * C * k * np.cos(Y) * F
        dz_ = u[:, 0] * A * k * np.cos(Z) * F - u[:, 1] * A * k * np.sin(Z) * F
        return -self.rho * np.stack([dx_, dy_, dz_], axis=1)

    def grad_u(self, x, t):
        """Gradient of u_x: (0, -k C sin ky, k A cos kz) F."""
        k, F = self.k, self.F(t)
        return F * np.stack([np.zeros(len(x)), -k * self.C * np.sin(k * x[:, 1]),
                             k * self.A * np.cos(k * x[:, 2])], axis=1)

    def x_u(self, x, t):
        """Unknowns of u_x in the 3D SPH(2) ordering (xx, yy, zz, 2xy, 2yz, 2zx)."""
        k, F, z = self.k, self.F(t), np.zeros(len(x))
        return F * np.stack([z, -k * k * self.C * np.cos(k * x[:, 1]),
                             -k * k * self.A * np.sin(k * x[:, 2]), z, z, z], axis=1)

    def laplacian_u(self, x, t):
        return -self.k**2 * self.velocity(x, t)[:, 0]

    def kinetic_energy(self, t, volume):
        """``E = rho/2 (A^2 + B^2 + C^2) F^2 V``: each component's mean square is the mean of
        its two squared amplitudes over a whole period."""
        return 0.5 * self.rho * (self.A**2 + self.B**2 + self.C**2) * volume * self.F(t) ** 2

    def umax(self, t):
        if not self._umax:
            self._umax.append(_max_speed(self.A, self.B, self.C, self.k))
        return self._umax[0] * self.F(t)
