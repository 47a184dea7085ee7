"""``Kinematic``: the kinematic surrogate (docs/metrics.md §3.2): particles advected by the
scene's exact velocity (RK4), the operators applied to the exact field at the particles. No
pressure, no solver; the layout (and the regularizer's history) is rebuilt on metrics steps
only unless the regularizer keeps a history (``layout_every_step``). The support may follow
the tracked deformation (``scheme/support=deformation``)."""

from taichi_sph2.schemes.base import Scheme, deformation_first, needs_exact_velocity


class Kinematic(Scheme):
    name = "kinematic"

    def __init__(self, support=None, label: str = "kinematic", layout_every_step: bool = False,
                 extra_effects: dict | None = None, reorder=None):
        super().__init__(support, label, extra_effects, reorder)
        self.layout_every_step = bool(layout_every_step)

    def check(self, scene) -> None:
        needs_exact_velocity(self.label, scene, "the kinematic surrogate advects the "
                             "particles with")

    def effects(self, scene) -> list:
        from taichi_sph2.effects.exact_advection import ExactAdvection
        from taichi_sph2.effects.exact_operators import ExactOperators
        from taichi_sph2.effects.layout import Layout

        return [*deformation_first(self.support), Layout(every_step=self.layout_every_step),
                ExactOperators(), ExactAdvection()]
