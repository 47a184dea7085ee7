"""B-spline kernels: cubic (Monaghan & Lattanzio 1985, support 2h) and quintic
(Morris, Fox & Zhu 1997, support 3h; normalisations in docs/operators.md §2)."""


import numpy as np
import taichi as ti

from taichi_sph2.kernels.base import SPHKernel, pi_norm


@ti.data_oriented
class CubicSpline(SPHKernel):
    r"""Cubic B-spline, support 2h.

    .. math:: f(q) = 1 - \tfrac32 q^2 + \tfrac34 q^3\ (q<1),\quad \tfrac14(2-q)^3\ (1\le q<2),
    .. math:: \sigma_2 = \frac{10}{7\pi h^2},\qquad \sigma_3 = \frac{1}{\pi h^3}.
    """

    name = "cubic_spline"
    support_factor = 2.0
    _sigma = {2: pi_norm(10.0 / 7.0), 3: pi_norm(1.0)}

    def f_np(self, q):
        q = np.asarray(q, dtype=np.float64)
        inner = 1.0 - 1.5 * q**2 + 0.75 * q**3
        outer = 0.25 * np.clip(2.0 - q, 0.0, None) ** 3
        return np.where(q < 1.0, inner, outer)

    def dfdq_np(self, q):
        q = np.asarray(q, dtype=np.float64)
        inner = -3.0 * q + 2.25 * q**2
        outer = -0.75 * np.clip(2.0 - q, 0.0, None) ** 2
        return np.where(q < 1.0, inner, outer)

    @ti.func
    def f(self, q):
        out = 0.25 * ti.max(2.0 - q, 0.0) ** 3
        if q < 1.0:
            out = 1.0 - 1.5 * q * q + 0.75 * q * q * q
        return out

    @ti.func
    def dfdq(self, q):
        out = -0.75 * ti.max(2.0 - q, 0.0) ** 2
        if q < 1.0:
            out = -3.0 * q + 2.25 * q * q
        return out


@ti.data_oriented
class QuinticSpline(SPHKernel):
    r"""Quintic B-spline, support 3h.

    .. math:: f(q) = (3-q)_+^5 - 6(2-q)_+^5 + 15(1-q)_+^5,\qquad
              \sigma_2 = \frac{7}{478\pi h^2},\ \sigma_3 = \frac{1}{120\pi h^3}.
    """

    name = "quintic_spline"
    support_factor = 3.0
    _sigma = {2: pi_norm(7.0 / 478.0), 3: pi_norm(1.0 / 120.0)}

    def f_np(self, q):
        def p(a):
            return np.clip(a - q, 0.0, None)

        return p(3.0) ** 5 - 6.0 * p(2.0) ** 5 + 15.0 * p(1.0) ** 5

    def dfdq_np(self, q):
        def p(a):
            return np.clip(a - q, 0.0, None)

        return -5.0 * (p(3.0) ** 4 - 6.0 * p(2.0) ** 4 + 15.0 * p(1.0) ** 4)

    @ti.func
    def f(self, q):
        a = ti.max(3.0 - q, 0.0)
        b = ti.max(2.0 - q, 0.0)
        c = ti.max(1.0 - q, 0.0)
        return a**5 - 6.0 * b**5 + 15.0 * c**5

    @ti.func
    def dfdq(self, q):
        a = ti.max(3.0 - q, 0.0)
        b = ti.max(2.0 - q, 0.0)
        c = ti.max(1.0 - q, 0.0)
        return -5.0 * (a**4 - 6.0 * b**4 + 15.0 * c**4)
