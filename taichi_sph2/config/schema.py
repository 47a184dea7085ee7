"""The structured configs of every group, stored in Hydra's ConfigStore (docs/index.md §2).

Each class a config builds has its own schema, made from its constructor
(:func:`taichi_sph2.config.structured.config_of`) and stored as ``<group>/base_<name>``; every
option file of the group starts from its class's (``defaults: [base_fixed, _self_]``) and names
it by ``_target_``. A misspelt key, a key the chosen class does not take (``regularizer=none
regularizer.lam=1``, ``scheme/projection=approximate scheme.projection.shift=1e-3``) or a
value of the wrong type therefore fails at composition, before any work. The classes are
found by :mod:`taichi_sph2.discovery` (a new regularizer, kernel, support or scheme module is
picked up without an edit here); ranges and allowed values are the constructors' own checks,
run by :mod:`taichi_sph2.config.build` before ``ti.init``.

``_partial_`` marks the classes whose build binds arguments that are no config keys: a
regularizer's and a kernel's dimension, a projection's density, the shifting's velocity scale
(the scene's physics), and the effects a scheme makes fresh for every run.
"""

from hydra.core.config_store import ConfigStore

#: the top-level config groups and the key the root config keeps for each (build's key check)
GROUPS = ("scene", "scheme", "regularizer", "kernel", "time", "output", "runtime", "neighbors",
          "objective")


def group_classes() -> dict[str, list[tuple[str, type, tuple, bool]]]:
    """``group -> [(name, class, bound arguments, partial)]`` of every structured config."""
    from inspect import signature

    from taichi_sph2.discovery import named_classes
    from taichi_sph2.effects.collision import Collision
    from taichi_sph2.effects.exact_projection import ExactProjection
    from taichi_sph2.effects.hyperviscosity import Hyperviscosity
    from taichi_sph2.effects.orthogonal_projection import OrthogonalProjection
    from taichi_sph2.effects.predictor_corrector import PredictorCorrector
    from taichi_sph2.effects.pressure_projection import PressureProjection
    from taichi_sph2.effects.reorder import Reorder
    from taichi_sph2.effects.shifting import Shifting
    from taichi_sph2.io.objective import Objective
    from taichi_sph2.io.output import OutputSettings
    from taichi_sph2.kernels import KERNELS
    from taichi_sph2.particles.neighbors import NeighborSettings
    from taichi_sph2.regularizers import REGULARIZERS
    from taichi_sph2.runtime import RuntimeConfig
    from taichi_sph2.schemes import Scheme
    from taichi_sph2.support import policies
    from taichi_sph2.time.stepping import TimeStepping

    return {
        "regularizer": [(n, c, ("dim",), True) for n, c in REGULARIZERS.items()],
        "kernel": [(n, c, ("dim",), True) for n, c in KERNELS.items()],
        "scheme": [(n, c, (), False) for n, c in named_classes("taichi_sph2.schemes",
                                                                 Scheme).items()],
        "scheme/support": [(n, c, (), False) for n, c in policies().items()],
        # the density and (where the class takes it) the gravity are the scene's physics
        "scheme/projection": [(c.name, c, ("rho", "g") if "g" in signature(c).parameters
                               else ("rho",), True)
                              for c in (PressureProjection, ExactProjection,
                                        OrthogonalProjection)],
        "scheme/hyperviscosity": [("hyperviscosity", Hyperviscosity, (), True)],
        "scheme/shifting": [("shifting", Shifting, ("U_max",), True)],
        "scheme/collision": [("collision", Collision, (), True)],
        "scheme/reorder": [("reorder", Reorder, (), True)],
        "scheme/integrator": [("predictor_corrector", PredictorCorrector, (), True)],
        "time": [("time", TimeStepping, (), False)],
        "output": [("output", OutputSettings, (), False)],
        "runtime": [("runtime", RuntimeConfig, (), False)],
        "neighbors": [("neighbors", NeighborSettings, (), False)],
        "objective": [("objective", Objective, (), False)],
    }


def register() -> None:
    from taichi_sph2.config.structured import config_of
    from taichi_sph2.io.checkpoint import register_resolvers
    from taichi_sph2.scenes.base import scene_classes

    register_resolvers()  # hydra.run.dir of a restart (conf/config.yaml)

    cs = ConfigStore.instance()
    for group, entries in group_classes().items():
        for name, cls, bound, partial in entries:
            cs.store(group=group, name=f"base_{name}",
                     node=config_of(cls, bound=bound, partial=partial))
    for cls in scene_classes().values():
        cs.store(group="scene", name=f"base_{cls.Config.name}", node=cls.Config)
    from taichi_sph2.config.help import help_config

    cs.store(group="hydra/help", name="taichi_sph2", node=help_config())  # --help
