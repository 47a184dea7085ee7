"""Wendland kernels (Wendland 1995, Adv. Comput. Math. 4, 389), support radius 2h.

Normalisations as in Dehnen & Aly 2012 (MNRAS 425, 1068, Table 1) rewritten for support 2h;
docs/operators.md §2 lists them. Verified by quadrature in ``tests/test_kernels.py``.
"""


import numpy as np
import taichi as ti

from taichi_sph2.kernels.base import SPHKernel, pi_norm


@ti.data_oriented
class WendlandC2(SPHKernel):
    r"""Wendland C2, the default kernel (docs/operators.md §2.2).

    .. math:: w = \alpha_d (1-q/2)^4 (1+2q),\quad 0\le q<2,\qquad
              \alpha_2 = \frac{7}{4\pi h^2},\ \alpha_3 = \frac{21}{16\pi h^3},
    .. math:: \partial w/\partial r = -\frac{5\alpha_d}{h}\, q\,(1-q/2)^3 .
    """

    name = "wendland_c2"
    support_factor = 2.0
    _sigma = {2: pi_norm(7.0 / 4.0), 3: pi_norm(21.0 / 16.0)}

    def f_np(self, q):
        t = np.clip(1.0 - 0.5 * q, 0.0, None)
        return t**4 * (1.0 + 2.0 * q)

    def dfdq_np(self, q):
        t = np.clip(1.0 - 0.5 * q, 0.0, None)
        return -5.0 * q * t**3

    @ti.func
    def f(self, q):
        t = ti.max(1.0 - 0.5 * q, 0.0)
        return t**4 * (1.0 + 2.0 * q)

    @ti.func
    def dfdq(self, q):
        t = ti.max(1.0 - 0.5 * q, 0.0)
        return -5.0 * q * t**3


@ti.data_oriented
class WendlandC4(SPHKernel):
    r"""Wendland C4 with support 2h; with ``s = q/2``:

    .. math:: w = \frac{c_d}{h^d} (1-s)^6 (1 + 6s + \tfrac{35}{3}s^2),\qquad
              c_2 = \frac{9}{4\pi},\ c_3 = \frac{495}{256\pi},
    .. math:: \frac{df}{dq} = -\frac{28}{3}\, s\,(1-s)^5 (1+5s).

    (Dehnen & Aly 2012 Table 1, support H = 2h.)
    """

    name = "wendland_c4"
    support_factor = 2.0
    _sigma = {2: pi_norm(9.0 / 4.0), 3: pi_norm(495.0 / 256.0)}

    def f_np(self, q):
        s = 0.5 * q
        t = np.clip(1.0 - s, 0.0, None)
        return t**6 * (1.0 + 6.0 * s + 35.0 / 3.0 * s * s)

    def dfdq_np(self, q):
        s = 0.5 * q
        t = np.clip(1.0 - s, 0.0, None)
        return -28.0 / 3.0 * s * t**5 * (1.0 + 5.0 * s)

    @ti.func
    def f(self, q):
        s = 0.5 * q
        t = ti.max(1.0 - s, 0.0)
        return t**6 * (1.0 + 6.0 * s + 35.0 / 3.0 * s * s)

    @ti.func
    def dfdq(self, q):
        s = 0.5 * q
        t = ti.max(1.0 - s, 0.0)
        return -28.0 / 3.0 * s * t**5 * (1.0 + 5.0 * s)
