"""Effects: one physical or numerical contribution to a time step each, one file per effect.

A scene's config names its effects in order; :class:`~taichi_sph2.effects.base.Pipeline`
checks at build time that every field an effect reads is written by the scene's initial state
or an earlier effect, allocates only the fields the named effects write, and times every
effect.
"""

from taichi_sph2.effects.base import Effect, ParticleState, Pipeline, StepContext

EFFECTS = {}


def register(cls):
    EFFECTS[cls.name] = cls
    return cls


def make_effect(name: str, **params) -> Effect:
    _load()
    if name not in EFFECTS:
        raise ValueError(f"effects: {name!r} is not one of {sorted(EFFECTS)}")
    return EFFECTS[name](**params)


def _load():
    """Import every module of this package once: each registers its effect (``@register``),
    so a new effect is one new file (CONTRIBUTING.md)."""
    import importlib
    import pkgutil

    for mod in pkgutil.iter_modules(__path__):
        if mod.name != "base":
            importlib.import_module(f"{__name__}.{mod.name}")


__all__ = ["EFFECTS", "Effect", "ParticleState", "Pipeline", "StepContext", "make_effect"]
