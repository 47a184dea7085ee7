"""cfg -> a runnable job. The only reader of the config: everything below gets plain values.

Every check happens here, before ``ti.init`` and before anything is written: unknown scene,
kernel, regularizer or effect names, a scene ``_target_`` that is no scene class, unknown
keys (``+scene.tend=1``: the scene's keys are its own config's fields), unknown or out-of-range
options, scene parameters (the scene's particles are built, NumPy only), an ``h/dx`` with too
few lattice neighbours or too much memory (docs/operators.md §3.5), bad runtime settings all raise
``ValueError`` naming the key and the allowed values.
"""

import math
from pathlib import Path

from omegaconf import DictConfig, OmegaConf

from taichi_sph2.job import Job
from taichi_sph2.scenes.base import positive as _positive


def build_spec(cfg: DictConfig):
    """Validate the whole config and return ``(RunSpec, RuntimeConfig)``."""
    from taichi_sph2.effects import EFFECTS, _load
    from taichi_sph2.kernels import KERNELS
    from taichi_sph2.regularizers import REGULARIZERS, make_regularizer
    from taichi_sph2.runtime import RuntimeConfig
    from taichi_sph2.scenes.runner import RunSpec
    from taichi_sph2.time.stepping import TimeStepping

    cls = _check_keys(cfg)
    sc = _scene_values(cfg, cls)
    effects = sc.pop("effects") or {}
    _load()
    for name in effects:
        if name not in EFFECTS:
            raise ValueError(f"scene.effects: {name!r} is not one of {sorted(EFFECTS)}")
    scene = cls.setup(sc)  # the scene's own checks (NumPy: its particles are built)
    ker = OmegaConf.to_container(cfg.kernel, resolve=True)
    if ker["name"] not in KERNELS:
        raise ValueError(f"kernel.name={ker['name']!r} is not one of {sorted(KERNELS)}")
    _positive("kernel.h_over_dx", ker["h_over_dx"])
    reg = {k: v for k, v in OmegaConf.to_container(cfg.regularizer, resolve=True).items()
           if v is not None}
    reg_name = reg.pop("name")
    if reg_name not in REGULARIZERS:
        raise ValueError(f"regularizer.name={reg_name!r} is not one of {sorted(REGULARIZERS)}")
    reg_obj = make_regularizer(reg_name, cls.dim, **reg)  # validates the options
    ts = TimeStepping(**OmegaConf.to_container(cfg.time, resolve=True))
    ts.validate()
    out = OmegaConf.to_container(cfg.output, resolve=True)
    _positive("output.metrics_every", out["metrics_every"])
    _positive("output.diverge_threshold", out["diverge_threshold"])
    _positive("output.energy_margin", out["energy_margin"], strict=False)
    if not (math.isfinite(out["umax_factor"]) and out["umax_factor"] > 1.0):
        raise ValueError(f"output.umax_factor={out['umax_factor']} must be > 1")
    formats = [out["format"]] if isinstance(out["format"], str) else list(out["format"])
    from taichi_sph2.io.snapshots import SnapshotWriter

    SnapshotWriter.check(formats)
    for key in ("snapshot_every", "checkpoint_every"):
        if out[key] is not None:
            _positive(f"output.{key}", out[key])
    nb = OmegaConf.to_container(cfg.neighbors, resolve=True)
    if nb["on_overflow"] not in ("grow", "error"):
        raise ValueError(f"neighbors.on_overflow={nb['on_overflow']!r} is not one of ('grow', 'error')")
    if nb["capacity"] is not None and nb["capacity"] < 1:
        raise ValueError(f"neighbors.capacity={nb['capacity']} must be >= 1 or null")
    _positive("neighbors.lam_A", nb["lam_A"], strict=False)
    support = _support(cfg, effects)
    _projection(cfg, effects)
    _hyperviscosity(cfg, effects)
    rt = RuntimeConfig(**OmegaConf.to_container(cfg.runtime, resolve=True))
    rt.validate()
    objective(cfg).validate()
    spec = RunSpec(
        scene=sc["name"], scene_params=sc, effects=effects, scene_class=cls, kernel=ker["name"],
        h_over_dx=float(ker["h_over_dx"]), regularizer=reg_name, regularizer_options=reg,
        capacity=nb["capacity"], on_overflow=nb["on_overflow"], lam_A=float(nb["lam_A"]),
        time=ts, metrics_every=float(out["metrics_every"]),
        output_times=tuple(out["output_times"]), diverge_threshold=float(out["diverge_threshold"]),
        energy_margin=float(out["energy_margin"]), umax_factor=float(out["umax_factor"]),
        snapshots=bool(out["snapshots"]), format=tuple(formats),
        snapshot_every=out["snapshot_every"], checkpoint_every=out["checkpoint_every"],
        support=support,
    )
    # effect parameters are validated by constructing them (cheap, no Taichi)
    from taichi_sph2.effects import make_effect

    for name, params in effects.items():
        try:
            make_effect(name, **(params or {}))
        except TypeError as exc:
            raise ValueError(f"scene.effects.{name}: {exc}") from exc
    _check_scene(spec, scene, KERNELS[ker["name"]].support_factor, reg_obj)
    return spec, rt


def _support(cfg: DictConfig, effects: dict) -> tuple:
    """``(name, options)`` of ``support=``; a framed support adds the deformation effect
    after the viscous predictor when the scene does not list it (``F`` is what it reads).
    Effects whose per-pair work assumes the isotropic kernel are refused with it."""
    from taichi_sph2.support import make_support

    from taichi_sph2.config.schema import SupportConf
    from taichi_sph2.support import option_keys, support_names

    sup = OmegaConf.to_container(cfg.support, resolve=True)
    name = sup.pop("name")
    if name not in support_names():
        raise ValueError(f"support.name={name!r} is not one of {support_names()}")
    keys = option_keys(name)
    default = SupportConf()
    for k, v in sup.items():  # one schema for every policy: a set key must be the policy's
        if k not in keys and v != getattr(default, k):
            raise ValueError(f"support.{k} is not an option of support={name} (its options: "
                             f"{list(keys) or 'none'})")
    sup = {k: v for k, v in sup.items() if k in keys}
    policy = make_support(name, **sup)  # validates the options
    if not policy.framed:
        return name, {}
    pp = effects.get("pressure_projection") or {}
    for bad, why in (("shifting" in effects, "scene.effects.shifting (its kernel-gradient force)"),
                     (pp.get("laplacian") == "classical",
                      "scene.effects.pressure_projection.laplacian=classical")):
        if bad:
            raise ValueError(f"support={name}: {why} assumes the isotropic kernel and is not "
                             "available with a framed support; use support=fixed")
    if "F" in policy.needs and "deformation" not in effects:
        items = list(effects.items())
        at = next((k + 1 for k, (e, _) in enumerate(items) if e == "viscosity"), 0)
        items.insert(at, ("deformation", {}))
        effects.clear()
        effects.update(items)
    return name, sup


PROJECTIONS = ("approximate", "exact", "orthogonal")


def _projection(cfg: DictConfig, effects: dict) -> None:
    """``projection=exact`` replaces the scene's ``pressure_projection`` (the SPH(2) Laplacian)
    by ``exact_projection`` (``K = D G``, docs/isph.md §4.6); ``projection=orthogonal`` replaces
    it and ``pressure_correction`` by ``orthogonal_projection`` (the V-orthogonal projection
    onto the kernel of the SPH(2) divergence, docs/isph.md §4.7)."""
    from taichi_sph2.effects.orthogonal_projection import DIVERGENCES, SOLVERS
    from taichi_sph2.operators.gmls import MAX_ORDER

    name, solver = cfg.projection.name, cfg.projection.get("solver")
    shift = cfg.projection.get("shift")
    divergence = cfg.projection.get("divergence")
    order, support = cfg.projection.get("gmls_order"), cfg.projection.get("gmls_support")
    if name not in PROJECTIONS:
        raise ValueError(f"projection.name={name!r} is not one of {list(PROJECTIONS)}")
    if solver is not None and (name != "orthogonal" or solver not in SOLVERS):
        raise ValueError(f"projection.solver={solver!r}: only projection=orthogonal takes a "
                         f"solver, one of {list(SOLVERS)}")
    if shift is not None and (name != "orthogonal" or not 0.0 <= float(shift) < 1.0):
        raise ValueError(f"projection.shift={shift!r}: only projection=orthogonal takes a shift "
                         "(of its divergence constraint, docs/isph.md §4.7), in [0, 1)")
    if divergence is not None and (name != "orthogonal" or divergence not in DIVERGENCES):
        raise ValueError(f"projection.divergence={divergence!r}: only projection=orthogonal "
                         f"takes a divergence, one of {list(DIVERGENCES)}")
    for key, value in (("gmls_order", order), ("gmls_support", support)):
        if value is not None and divergence != "gmls":
            raise ValueError(f"projection.{key}={value!r}: only projection.divergence=gmls "
                             "takes it")
    if order is not None and not 1 <= int(order) <= MAX_ORDER:
        raise ValueError(f"projection.gmls_order={order!r} must be in 1..{MAX_ORDER}")
    if support is not None and not (math.isfinite(float(support)) and float(support) >= 1.0):
        raise ValueError(f"projection.gmls_support={support!r} must be finite and >= 1 (a "
                         "multiple of the SPH(2) support)")
    if name == "approximate":
        return
    if "pressure_projection" not in effects:
        raise ValueError(f"projection={name}: scene {cfg.scene.name!r} has no pressure projection")
    params = dict(effects["pressure_projection"] or {})
    new = {"exact": "exact_projection", "orthogonal": "orthogonal_projection"}[name]
    # the effect's own options a user set (``+scene.effects.orthogonal_projection.shift=..``)
    # go on top of what the projection group gives, in the place of the PPE
    kw = ({"rho": params.get("rho", 1.0)} | ({"solver": solver} if solver else {})
          | ({"shift": float(shift)} if shift is not None else {})
          | ({"divergence": divergence} if divergence is not None else {})
          | ({"gmls_order": order} if order is not None else {})
          | ({"gmls_support": float(support)} if support is not None else {})
          | dict(effects.get(new) or {}))
    items = [(new, kw) if e == "pressure_projection"
             else (e, p) for e, p in effects.items()
             if e != new and not (name == "orthogonal" and e == "pressure_correction")]
    effects.clear()
    effects.update(items)


HYPERVISCOSITIES = ("none", "sph2", "sph2_8")
#: each hyperviscosity option's coefficient key (docs/isph.md §3.1-3.2)
_HV_KEYS = {"sph2": "nu4", "sph2_8": "nu8"}


def _hyperviscosity(cfg: DictConfig, effects: dict) -> None:
    """``hyperviscosity=sph2`` (order 4) or ``sph2_8`` (order 8) puts the ``hyperviscosity``
    effect (docs/isph.md §3.1) right after the scene's viscous predictor, whose ``u*`` it
    smooths before the projection."""
    hv = cfg.hyperviscosity
    if hv.name not in HYPERVISCOSITIES:
        raise ValueError(f"hyperviscosity.name={hv.name!r} is not one of {list(HYPERVISCOSITIES)}")
    own = _HV_KEYS.get(hv.name)
    for key in _HV_KEYS.values():
        if key != own and hv[key] != 0.0:
            takes = f"takes {own}" if own else "takes no coefficient"
            uses = next(n for n, k in _HV_KEYS.items() if k == key)
            raise ValueError(f"hyperviscosity.{key}={hv[key]}: hyperviscosity={hv.name} {takes} "
                             f"(use hyperviscosity={uses})")
    if hv.name == "none":
        if "hyperviscosity" in effects:  # it would run where the dict puts it, after the step
            raise ValueError("scene.effects.hyperviscosity: choose it with hyperviscosity=sph2 "
                             "(hyperviscosity.nu4=...) or sph2_8 (hyperviscosity.nu8=...), which "
                             "places it after the viscous predictor")
        return
    _positive(f"hyperviscosity.{own}", hv[own])
    if "viscosity" not in effects:
        raise ValueError(f"hyperviscosity={hv.name}: scene {cfg.scene.name!r} has no viscous "
                         "predictor (scene.effects.viscosity) to follow")
    kw = {own: float(hv[own])} | dict(effects.get("hyperviscosity") or {})
    items = [(e, p) for e, p in effects.items() if e != "hyperviscosity"]
    at = next(k + 1 for k, (e, _) in enumerate(items) if e == "viscosity")
    items.insert(at, ("hyperviscosity", kw))
    effects.clear()
    effects.update(items)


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
    """Reject keys that no code reads (``+scene.tend=1`` would be stored and ignored); the
    scene's keys are those of the class its ``_target_`` names. Returns that class."""
    import difflib
    from dataclasses import fields

    from taichi_sph2.config.schema import GROUPS

    allowed = {"study", "restart", *GROUPS}
    for key in cfg:
        if key not in allowed:
            raise ValueError(f"{key} is not a config key (allowed: {', '.join(sorted(allowed))})")
    cls = _scene_class(cfg)
    for group, node in GROUPS.items():
        names = cls.keys() if group == "scene" else [f.name for f in fields(node)]
        for key in cfg[group]:
            if key not in names:
                close = difflib.get_close_matches(str(key), names, n=1)
                hint = f"; did you mean {group}.{close[0]}?" if close else ""
                raise ValueError(f"{group}.{key} is not a {group} option (allowed: "
                                 f"{', '.join(names)}){hint}")
    return cls


#: a run asks for twice the SPH(2) unknowns among the lattice neighbours (10 in 2D, 18 in 3D)
RUN_NEIGHBOUR_FACTOR = 2


def _check_scene(spec, sc, support_factor: float, reg) -> None:
    """The time step of the scene ``sc`` (built from its parameters: NumPy, no Taichi) and
    an h/dx with enough neighbours and memory (docs/operators.md §3.5)."""
    from taichi_sph2.operators.limits import check_support, sph2_unknowns

    spec.time.resolve(sc.t_end, sc.exact, spec.h_over_dx * sc.dx)
    check_support(sc.dim, support_factor, spec.h_over_dx, len(sc.x), name="kernel.h_over_dx",
                  need=RUN_NEIGHBOUR_FACTOR * sph2_unknowns(sc.dim), capacity=spec.capacity,
                  lattice_h0=getattr(reg, "h0", "lattice") != "continuum")


def objective(cfg: DictConfig):
    """The number the run returns to a sweeper (:class:`~taichi_sph2.io.objective.Objective`)."""
    from taichi_sph2.io.objective import Objective

    return Objective(**OmegaConf.to_container(cfg.objective, resolve=True))


def build_run(cfg: DictConfig, out_dir: Path, dir_key: str = "out_dir") -> Job:
    """Validate ``cfg`` and refuse a directory that already holds a run (never overwrite),
    unless ``restart`` names a checkpoint of that run that ``cfg`` may continue."""
    spec, rt = build_spec(cfg)
    ck = _restart(cfg, Path(out_dir), spec)
    if ck is None:
        for name in ("result.json", "metrics.csv", "pipeline.json"):
            if (Path(out_dir) / name).exists():
                raise ValueError(f"{dir_key}={out_dir} already holds a run ({name}): "
                                 "choose a new directory")
    return Job(cfg, out_dir, spec, rt, restart=ck, objective=objective(cfg))


def _restart(cfg: DictConfig, out_dir: Path, spec):
    """The checkpoint ``restart`` names (None: a fresh run), checked against ``cfg``: same
    package version, same config but scene.t_end and output.* (docs/metrics.md, "Checkpoint
    and restart"), in its own run directory."""
    import os

    from taichi_sph2 import __version__
    from taichi_sph2.io import checkpoint

    restart = cfg.get("restart")
    ck = checkpoint.resolve(restart, out_dir)
    if ck is None:
        return None
    if os.path.abspath(checkpoint.run_dir_of(ck)) != os.path.abspath(out_dir):
        raise ValueError(f"restart={restart}: continues in the checkpoint's run directory "
                         f"{checkpoint.run_dir_of(ck)}, not {out_dir}")
    try:
        meta = checkpoint.load(ck)[1]
    except (OSError, ValueError, KeyError) as exc:
        raise ValueError(f"restart={restart}: {ck} is not a readable checkpoint ({exc})") from exc
    checkpoint.check(ck, meta, OmegaConf.to_container(cfg, resolve=True), __version__,
                     float(spec.scene_params["t_end"]))
    return Path(os.path.abspath(ck))
