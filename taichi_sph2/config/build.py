"""cfg -> the run's objects (:class:`~taichi_sph2.simulation.runner.RunSpec`). The only
reader of the config: everything below gets built objects (:func:`taichi_sph2.job.build_run`
turns them into a job).

Every group's node names its class (``_target_``) and Hydra instantiates it
(:func:`taichi_sph2.config.structured.build`): the scheme with its components, the
regularizer and the kernel (partials: the dimension is bound here), the time stepping, the
output and neighbour settings, the runtime, the objective. Each constructor checks its own
values, so nothing is copied or checked twice here. What only the whole config can check
happens here too, before ``ti.init`` and before anything is written: the keys of the root and
of the scene (the scene's own config class, the one its ``_target_`` names), the scene's
parameters (its particles are built, NumPy only), whether the scheme fits the scene
(:meth:`~taichi_sph2.schemes.base.Scheme.check`), the time step against ``t_end``, an ``h/dx``
with too few lattice neighbours or too much memory (docs/operators.md §3.5), and the
objective's metric against the columns the run can write. Every failure is a ``ValueError``
naming the key and the allowed values.
"""


from omegaconf import DictConfig, OmegaConf

from taichi_sph2.config.structured import build


def build_spec(cfg: DictConfig):
    """Validate the whole config and return ``(RunSpec, RuntimeConfig)``."""
    from taichi_sph2.regularizers import bind_regularizer
    from taichi_sph2.simulation.runner import RunSpec

    cls = _check_keys(cfg)
    sc = _scene_values(cfg, cls)
    kernel = build(cfg.kernel, "kernel", dim=cls.dim, _partial_=False)
    scene = _setup(cls, sc, kernel)  # the scene's own checks (NumPy: its particles are built)
    regularizer = build(cfg.regularizer, "regularizer")
    reg_obj = bind_regularizer(regularizer, cls.dim)  # its options' checks
    scheme = build(cfg.scheme, "scheme")
    _check_fits(scheme, scene)
    effects = scheme.pipeline(scene)
    spec = RunSpec(
        scene=sc["name"], scene_params=sc, scene_class=cls, scheme=scheme, kernel=kernel,
        regularizer=regularizer, time=build(cfg.time, "time"), output=build(cfg.output, "output"),
        neighbors=build(cfg.neighbors, "neighbors"),
    )
    rt = build(cfg.runtime, "runtime")
    rt.validate()
    spec.objective = objective(cfg)
    _check_scene(spec, scene, reg_obj, effects, spec.objective)
    return spec, rt


def _check_fits(scheme, scene) -> None:
    """The scheme's refusal of the scene, a part named by its config option."""
    from taichi_sph2.config.options import option_text
    from taichi_sph2.schemes.base import RefusedPart

    try:
        scheme.check(scene)
    except RefusedPart as exc:
        raise ValueError(exc.render(option_text)) from exc


def _setup(cls, sc: dict, kernel):
    """The scene's particles (a scene with wall layers sizes them by the kernel's support)."""
    from taichi_sph2.scenes.base import build_scene

    return build_scene(cls, sc, support=kernel.support_factor * kernel.h_over_dx)


def _scene_class(cfg: DictConfig):
    """The scene class ``scene._target_`` names (docs/index.md §2)."""
    from taichi_sph2.scenes.base import scene_class, scene_classes

    target = cfg.scene.get("_target_") if "_target_" in cfg.scene else None
    if not target:
        raise ValueError("scene._target_ is missing: a scene file names its class (one of "
                         f"{', '.join(sorted(scene_classes()))})")
    try:
        return scene_class(target)
    except ValueError as exc:
        raise ValueError(f"{exc}; one of {', '.join(sorted(scene_classes()))}") from exc


def _scene_values(cfg: DictConfig, cls) -> dict:
    """The scene's values, typed by its own config dataclass (a wrong type names the key)."""
    from omegaconf.errors import OmegaConfBaseException

    try:
        node = OmegaConf.merge(OmegaConf.structured(cls.Config),
                               OmegaConf.to_container(cfg.scene, resolve=True))
    except OmegaConfBaseException as exc:
        raise ValueError(f"scene.{getattr(exc, 'key', '')}: {getattr(exc, 'msg', exc)}") from exc
    return OmegaConf.to_container(node, resolve=True)


def _check_keys(cfg: DictConfig):
    """Reject root keys that no code reads, and scene keys its class does not have (the other
    groups' keys are their classes' own, checked at composition). Returns the scene class."""
    import difflib
    from dataclasses import fields

    from taichi_sph2.config.schema import GROUPS

    allowed = {"study", "restart", *GROUPS}
    for key in cfg:
        if key not in allowed:
            raise ValueError(f"{key} is not a config key (allowed: {', '.join(sorted(allowed))})")
    for key in GROUPS:
        if key not in cfg:
            raise ValueError(f"{key}: the config has no {key} group")
    cls = _scene_class(cfg)
    names = [f.name for f in fields(cls.Config)]
    for key in cfg.scene:
        if key not in names:
            close = difflib.get_close_matches(str(key), names, n=1)
            hint = f"; did you mean scene.{close[0]}?" if close else ""
            raise ValueError(f"scene.{key} is not a scene option (allowed: "
                             f"{', '.join(names)}){hint}")
    return cls


#: a run asks for twice the SPH(2) unknowns among the lattice neighbours (10 in 2D, 18 in 3D)
RUN_NEIGHBOUR_FACTOR = 2


def _check_scene(spec, sc, reg, effects, obj) -> None:
    """The time step of the scene ``sc`` (built from its parameters: NumPy, no Taichi), an h/dx
    with enough neighbours and memory (docs/operators.md §3.5), the pipeline's reads and
    writes, and the objective's metric (a column the run can write)."""
    from taichi_sph2.effects import Pipeline
    from taichi_sph2.metrics.observers import possible_columns
    from taichi_sph2.operators.limits import check_support, sph2_unknowns

    h_over_dx = spec.kernel.h_over_dx
    spec.time.resolve(sc.t_end, sc.exact, h_over_dx * sc.dx)
    check_support(sc.dim, spec.kernel.support_factor, h_over_dx, len(sc.x),
                  name="kernel.h_over_dx", need=RUN_NEIGHBOUR_FACTOR * sph2_unknowns(sc.dim),
                  capacity=spec.neighbors.capacity,
                  lattice_h0=getattr(reg, "h0", "lattice") != "continuum")
    try:
        Pipeline(effects, provided=("x", "V", "ids", "kind") + tuple(sc.initial))
    except ValueError as exc:
        raise ValueError(f"scheme={spec.scheme.label}: {exc}") from exc
    obj.resolve(possible_columns(sc.exact, sc.dim, effects))


def objective(cfg: DictConfig):
    """The number the run returns to a sweeper (:class:`~taichi_sph2.io.objective.Objective`)."""
    obj = build(cfg.objective, "objective")
    obj.validate()
    return obj
