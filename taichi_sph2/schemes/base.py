"""The scheme protocol (docs/isph.md §1.4): a scheme turns a scene into the numerical pipeline.

A scene states its physics: the particles and their kinds, the initial state, the exact
solution, the physical coefficients (``SceneSetup.physics``). A scheme chooses the numerics:
the support of the operators, the projection, the numerical dissipation, the shifting, the
solver of each, and returns the ordered effects of one step (:meth:`Scheme.effects`), fresh
for every run. :meth:`Scheme.check` refuses a scene the scheme cannot run, before any work
(orthogonal projection with walls, a dynamic scheme on a scene without a velocity). Schemes
are built by Hydra from ``conf/scheme/<name>.yaml`` (``_target_`` a subclass of :class:`Scheme`;
its components are sub-groups, ``scheme/support``, ``scheme/projection``, ...).
"""


class Scheme:
    """Base class: ``name`` (its class's config name), ``support`` (a support policy,
    :mod:`taichi_sph2.support`) and the two methods below."""

    name = "scheme"

    def __init__(self, support=None, label: str = "", extra_effects: dict | None = None,
                 reorder=None):
        from taichi_sph2.support.fixed import FixedSupport

        self.support = support if support is not None else FixedSupport()
        self.label = label or self.name
        no_keys_without_a_class("reorder", reorder)
        self.reorder = reorder or None
        if self.reorder is not None:
            located_part("scheme.reorder", self.reorder)
        self.extra_effects = dict(extra_effects or {})
        for key, make in self.extra_effects.items():
            if not callable(make):
                raise ValueError(f"scheme.extra_effects.{key} must name an effect class "
                                 "(_target_: <module>.<Class>, _partial_: true)")

    def check(self, scene) -> None:
        """Raise ``ValueError`` (naming the scheme key and the way out) if ``scene`` (a
        :class:`~taichi_sph2.scenes.base.SceneSetup`) cannot run with this scheme."""

    def effects(self, scene) -> list:
        """The effects of one step, in order, as new objects (each run its own)."""
        raise NotImplementedError

    def pipeline(self, scene) -> list:
        """:meth:`effects`, the cell ``reorder`` if chosen (it runs first, docs/isph.md §8)
        and the user's ``extra_effects`` (a diagnostic, a forcing: each a partial of an
        :class:`~taichi_sph2.effects.base.Effect` class, made fresh here; the pipeline places
        it by its phase, then after the scheme's own)."""
        from taichi_sph2.effects.base import Effect

        head = [self.reorder()] if self.reorder is not None else []
        extra = []
        for key, make in self.extra_effects.items():
            effect = make()
            if not isinstance(effect, Effect):
                raise ValueError(f"scheme.extra_effects.{key}: {type(effect).__name__} is not "
                                 "an Effect")
            extra.append(effect)
        return head + self.effects(scene) + extra

    def describe(self) -> dict:
        """What result.json and pipeline.json record of the scheme."""
        return {"scheme": self.label, "class": type(self).__name__,
                "support": getattr(self.support, "name", "fixed"),
                "reorder": self.reorder is not None,
                "extra_effects": sorted(self.extra_effects)}


class RefusedPart(ValueError):
    """A scheme's refusal that names one of its parts: ``template`` holds ``{option}``, which
    the config build fills with the config option that built ``part`` in ``group``
    (``scheme/projection=orthogonal_gmls``, :func:`taichi_sph2.config.options.option_text`:
    the config layer reads conf/, a scheme does not). Without it, the part's class name."""

    def __init__(self, template: str, group: str, part):
        self.template, self.group, self.part = template, group, part
        super().__init__(template.format(option=f"{group}={type(part).__name__}"))

    def render(self, option_text) -> str:
        return self.template.format(option=option_text(self.group, self.part))


def needs_exact_velocity(label: str, scene, what: str) -> None:
    """Refuse (``ValueError``) a scene without an exact velocity field, which ``what`` (the
    scheme's use of it) needs: the dam break, the cavity and the drop's references give
    measurements, not a field at every point."""
    if scene.exact is None or not hasattr(scene.exact, "velocity"):
        raise ValueError(f"scheme={label}: {what} the scene's exact velocity field, and this "
                         "scene has none (choose its default scheme, or a scene with an exact "
                         "flow: scene=taylor_green, scene=static_disorder, ...)")


def no_keys_without_a_class(key: str, part) -> None:
    """A component given as keys but no class (``+scheme.hyperviscosity.nu4=1e-5`` with
    ``scheme/hyperviscosity=none``) is refused, naming the sub-group to choose from."""
    if hasattr(part, "keys") and len(part) and "_target_" not in part:
        raise ValueError(f"scheme.{key}: {sorted(part.keys())} set, but no scheme/{key} option "
                         f"is chosen (choose one: scheme/{key}=<option>, conf/scheme/{key}/)")


def located_part(path: str, make, rename: tuple[str, str] | None = None):
    """``make()``, its error naming the config path of the part (``scheme.reorder.every=0
    ...``); ``rename``: an effect's keyword and the scheme key it comes from."""
    from taichi_sph2.messages import located

    try:
        return make()
    except (TypeError, ValueError) as exc:
        msg = str(exc).split("\n")[0]
        if rename and msg.startswith(rename[0] + "="):
            msg = rename[1] + msg[len(rename[0]):]
        raise ValueError(located(path, msg)) from exc


def deformation_first(support) -> list:
    """``[Deformation()]`` where the support reads the tracked deformation gradient ``F``."""
    if "F" in getattr(support, "needs", ()):
        from taichi_sph2.effects.deformation import Deformation

        return [Deformation()]
    return []
