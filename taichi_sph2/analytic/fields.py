"""Analytic scalar fields for operator studies (``static_disorder``), with the same interface
as :class:`~taichi_sph2.analytic.taylor_green.TaylorGreen` for the first velocity component:
``velocity(x, t)[:, 0] = phi``, ``grad_u``, ``x_u`` (unknowns), ``laplacian_u``; ``U``, ``k``
and ``F`` give the error normalisation scales."""

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class SinField:
    """``phi = sin(k x) cos(k y)`` (docs/metrics.md §2.1)."""

    k: float = 2 * np.pi
    U: float = 1.0
    metrics = ("operators",)  # docs/metrics.md §4: operator errors only

    def F(self, t):
        return 1.0

    def velocity(self, x, t=0.0):
        phi = self.U * np.sin(self.k * x[:, 0]) * np.cos(self.k * x[:, 1])
        return np.stack([phi, np.zeros_like(phi)], axis=1)

    def grad_u(self, x, t=0.0):
        k, U = self.k, self.U
        return U * k * np.stack([np.cos(k * x[:, 0]) * np.cos(k * x[:, 1]),
                                 -np.sin(k * x[:, 0]) * np.sin(k * x[:, 1])], axis=1)

    def x_u(self, x, t=0.0):
        k, U = self.k, self.U
        phi = self.velocity(x)[:, 0]
        return np.stack([-k * k * phi, -k * k * phi,
                         -2 * U * k * k * np.cos(k * x[:, 0]) * np.sin(k * x[:, 1])], axis=1)

    def laplacian_u(self, x, t=0.0):
        return -2 * self.k**2 * self.velocity(x)[:, 0]


@dataclass(frozen=True)
class QuadraticField:
    """``phi = 1/2 (a x^2 + b y^2) + c x y`` about the box centre; SPH(2) is exact on it
    (non-periodic: use for interior particles of an open layout)."""

    a: float = 1.0
    b: float = -2.0
    c: float = 0.5
    centre: float = 0.5
    U: float = 1.0
    k: float = 1.0
    metrics = ("operators",)

    def F(self, t):
        return 1.0

    def velocity(self, x, t=0.0):
        z = x - self.centre
        phi = 0.5 * (self.a * z[:, 0] ** 2 + self.b * z[:, 1] ** 2) + self.c * z[:, 0] * z[:, 1]
        return np.stack([phi, np.zeros_like(phi)], axis=1)

    def grad_u(self, x, t=0.0):
        z = x - self.centre
        return np.stack([self.a * z[:, 0] + self.c * z[:, 1], self.b * z[:, 1] + self.c * z[:, 0]], 1)

    def x_u(self, x, t=0.0):
        one = np.ones(len(x))
        return np.stack([self.a * one, self.b * one, 2 * self.c * one], axis=1)

    def laplacian_u(self, x, t=0.0):
        return (self.a + self.b) * np.ones(len(x))


FIELDS = {"sin": SinField, "quadratic": QuadraticField}
