"""``shifting``: optional particle shifting with the second-order ALE Taylor correction
(docs/isph.md §7, PS-A, the Asai-group LS-SPH recipe). Off in the paper's experiments.

    dr_i = -C_PS U_max dt h sum_j V_j [1 + R_PS (w_ij / w(dx))^n_PS] grad w_ij,  |dr_i| <= 0.2 h
    u_i <- u_i + dr_i . <grad u>_(2),i + 1/2 s(dr_i) . x_i^(u)     (per component)

The layout is rebuilt at the updated positions r^{n+1} first (shifting then costs a second
layout per step), so dr and the gradients of u^{n+1} belong to the same configuration. With a
history-carrying regularizer (kalman) that second layout and evaluation use the stored
covariance and the velocity's mean as the prior but do not advance them: the filter takes one
step per time step.
"""

import numpy as np

from taichi_sph2.effects import register
from taichi_sph2.effects.base import Effect
from taichi_sph2.operators.monomials import monomials


@register
class Shifting(Effect):
    name = "shifting"
    reads = ("x", "V", "u", "layout")
    writes = ("x", "u", "shift")

    needs_operators = True

    def __init__(self, C_PS: float = 1.5, R_PS: float = 0.2, n_PS: float = 4.0,
                 cap_over_h: float = 0.2, U_max: float = 1.0):
        self.C, self.R, self.n, self.cap, self.U = map(float, (C_PS, R_PS, n_PS, cap_over_h, U_max))

    def setup(self, state, ctx):
        self.shapes = {"u": (state.dim,), "shift": (state.dim,)}
        super().setup(state, ctx)

    def apply(self, state, ctx):
        ops = ctx.ops
        ops.update(state["x"], state["V"], advance_history=False)
        h = ops.h
        w_dx = float(ops.engine.kernel.w_np(ops.dx, h))
        dr = np.zeros((len(state["x"]), state.dim))
        ops.engine.shifting_displacement(
            ops.x, ops.V, ops.nl.nbr, ops.nl.count, ops.domain.box_array(), h, w_dx,
            self.C * self.U * ctx.dt * h, self.R, self.n, self.cap * h, dr)
        out = ops.apply(state["u"], group="u", commit=False)
        s = monomials(dr)
        state["u"][:] = (state["u"] + np.einsum("ia,ika->ik", dr, out["g2"])
                         + 0.5 * np.einsum("im,ikm->ik", s, out["x"]))
        state["shift"][:] = dr
        state["x"] = ctx.wrap(state["x"] + dr)
