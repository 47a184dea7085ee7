"""``none``: the direct full-inverse solve, ``x_i = M_i^-1 y_i`` (docs/operators.md §5.3, FI).

The reference every other regularizer is compared with. Exact for quadratic fields on any
layout where M_i is invertible; where it is singular the lattice operator H0^-1 is used and the
particle is flagged (``flags.M_SINGULAR``).
"""

import taichi as ti

from taichi_sph2.regularizers.base import LayoutPolicy, check_options


@ti.data_oriented
class NoRegularization(LayoutPolicy):
    name = "none"

    def __init__(self, dim: int, **options):
        super().__init__(dim)
        check_options(self.name, options, self.option_keys)

    @ti.func
    def solve(self, M, H0, H0inv, p: ti.template()):
        R, singular = self.direct(M, H0inv)
        return R, 0.0, singular
