"""``position_update``: ``r^{n+1} = r^n + dt u^{n+1}`` (docs/isph.md §6, Asai et al.
2012 style), wrapped into the periodic box."""

from taichi_sph2.effects import register
from taichi_sph2.effects.base import Effect


@register
class PositionUpdate(Effect):
    name = "position_update"
    reads = ("x", "u")
    writes = ("x",)

    def apply(self, state, ctx):
        state["x"] = ctx.wrap(state["x"] + ctx.dt * state["u"])
