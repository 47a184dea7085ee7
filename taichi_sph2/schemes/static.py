"""``Static``: operators on a frozen layout (the ``static_disorder`` scene, docs/metrics.md
§3.3): the layout, then the operators applied to the scene's exact field; nothing moves."""

from taichi_sph2.schemes.base import Scheme, needs_exact_velocity


class Static(Scheme):
    name = "static"

    def __init__(self, support=None, label: str = "static", extra_effects: dict | None = None):
        super().__init__(support, label, extra_effects)

    def check(self, scene) -> None:
        needs_exact_velocity(self.label, scene, "the operators are applied to")
        if getattr(self.support, "needs", ()):
            raise ValueError(f"scheme/support={self.support.name} needs a flow to follow "
                             f"({', '.join(self.support.needs)}); a static layout has none")

    def effects(self, scene) -> list:
        from taichi_sph2.effects.exact_operators import ExactOperators
        from taichi_sph2.effects.layout import Layout

        return [Layout(), ExactOperators()]
