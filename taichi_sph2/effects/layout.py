"""``layout``: neighbour search, geometry (A, L, grad~w, G, M) and the regularized solve
operator, once per particle configuration (formulation §5.1 step 0)."""

from taichi_sph2.effects import register
from taichi_sph2.effects.base import Effect


@register
class Layout(Effect):
    name = "layout"
    reads = ("x", "V")
    writes = ("layout",)
    needs_operators = True

    def __init__(self, every_step: bool = True):
        self.every_step = every_step

    def apply(self, state, ctx):
        if ctx.ops.stateful or ctx.is_sample_step or self.every_step:
            ctx.ops.update(state["x"], state["V"])
