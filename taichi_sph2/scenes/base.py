"""Scenes as classes (docs/isph.md §10): each declares its dimension, its own config (a
dataclass: the Hydra scene file names the class by ``_target_`` and may set only its fields),
its particle kinds, its initial state, its exact solution (with the metrics it supports) and
its physics (viscosity, density, a velocity scale: :class:`Physics`). The numerics are the
scheme's (:mod:`taichi_sph2.schemes`): a scene file names its default scheme in its defaults
list (``override /scheme@_global_.scheme: accurate``), and a command-line ``scheme=`` wins.

A new scene is a new module with a :class:`Scene` subclass and a ``conf/scene/<name>.yaml``
whose ``_target_`` is the class (CONTRIBUTING.md shows one). Everything here is NumPy: a scene
is built once more, before any work, to validate its parameters (docs/index.md §2); importing a
scene module imports no Taichi (the config schema imports them all)."""

from dataclasses import dataclass, fields

import numpy as np

#: particle kinds (``ParticleState["kind"]``): fluid, and fixed wall particles (docs/walls.md §1)
from taichi_sph2.particles.kinds import KINDS  # noqa: E402  (re-exported for scenes)


@dataclass
class Physics:
    """What the scheme takes from the scene (docs/isph.md §1): the kinematic viscosity ``nu``
    [m^2/s], the density ``rho`` [kg/m^3], a velocity scale ``U`` [m/s] (the shifting's), the
    gravity ``g`` [m/s^2] (a vector; None: none). A scene without a flow has no physics."""

    nu: float | None = None
    rho: float | None = None
    U: float | None = None
    g: tuple | None = None


@dataclass
class SceneSetup:
    x: np.ndarray
    V: np.ndarray
    domain: object  # taichi_sph2.particles.domain.Domain
    exact: object
    dx: float
    t_end: float
    initial: dict  # field name -> callable(x) for fields the pipeline allocates
    kind: np.ndarray | None = None  # per particle, values of KINDS (None: all fluid)
    #: ``(window [s], tol [-])``: stop (status ok) once the kinetic energy ``ke`` changed by
    #: less than ``tol`` relative over ``window`` simulated seconds (docs/walls.md §3)
    steady: tuple | None = None
    #: the physical coefficients a flow scheme reads (None: no flow, a static layout)
    physics: Physics | None = None
    #: the fluid has a free surface (the scheme detects it each step and takes p = 0 there,
    #: docs/free_surface.md); a scene without one allocates nothing for it
    free_surface: bool = False
    #: the fluid's area (2D) or volume (3D) where it is not the box's (a drop, a tank)
    measure: float | None = None

    def __post_init__(self):
        if self.kind is None:
            self.kind = np.full(len(self.x), KINDS["fluid"], dtype=np.int8)

    @property
    def dim(self) -> int:
        return self.x.shape[1]

    @property
    def volume(self) -> float:
        """The fluid's area (2D) or volume (3D): ``measure`` if the scene gives it, else the
        periodic box's."""
        return float(self.measure) if self.measure is not None else float(np.prod(self.domain.length))


@dataclass
class SceneConf:
    """The keys every scene has; a scene's own config subclasses it."""

    _target_: str = ""
    name: str = ""
    t_end: float = 0.0
    #: [dx] a seeded jitter of the fluid's initial positions, ``perturb dx U[-1/2, 1/2]^d``
    #: (0: the scene's own layout, untouched); walls stay on their lattice (:func:`build_scene`)
    perturb: float = 0.0
    perturb_seed: int = 0  # [-] the jitter's seed (numpy.random.default_rng)


@dataclass
class PeriodicFlowConf(SceneConf):
    """The keys of a flow on the periodic box [-1,1]^d with an exact solution (Taylor-Green,
    ABC): lattice spacing, viscosity, density, wavenumber (docs/metrics.md §1)."""

    dx: float = 0.05  # [m]
    nu: float = 1.0e-3  # [m^2/s]
    rho: float = 1.0  # [kg/m^3]
    k: float = np.pi  # [1/m]

    @staticmethod
    def check(cfg: dict, positive_keys=()) -> None:
        """dx, rho, k and ``positive_keys`` > 0; nu, t_end >= 0 (a ``ValueError`` names the key)."""
        for key in ("dx", "rho", "k", *positive_keys):
            positive(f"scene.{key}", cfg[key])
        for key in ("nu", "t_end"):
            positive(f"scene.{key}", cfg[key], strict=False)


class Scene:
    """Base class: ``Config`` (a :class:`SceneConf` subclass), ``dim`` and ``kinds``;
    ``setup(cfg)`` validates the plain config values and returns a :class:`SceneSetup`.
    ``uses_support``: ``setup(cfg, support=r_c / dx)`` gets the run's kernel support radius in
    lattice spacings (the wall layers of docs/walls.md §1); ``outputs`` adds files and
    result.json entries at the end of an ok run."""

    Config = SceneConf
    dim = 2
    kinds: tuple[str, ...] = ("fluid",)
    uses_support = False

    @classmethod
    def keys(cls) -> list[str]:
        return [f.name for f in fields(cls.Config)]

    @classmethod
    def setup(cls, cfg: dict) -> SceneSetup:  # pragma: no cover
        raise NotImplementedError

    @classmethod
    def outputs(cls, sc: SceneSetup, state, ctx) -> tuple[dict, dict]:
        """``(files, info)`` after an ok run: file name -> bytes for the run directory, and
        entries for result.json's ``info`` (default: none)."""
        return {}, {}


def positive(name, value, strict=True):
    """Raise ``ValueError`` naming the key unless ``value`` is finite and > 0 (>= 0)."""
    if not np.isfinite(value):
        raise ValueError(f"{name}={value} must be finite")
    if not (value > 0 if strict else value >= 0):
        raise ValueError(f"{name}={value} must be {'> 0' if strict else '>= 0'}")


#: the largest ``scene.perturb`` [dx]: a jitter of half a spacing can put two neighbours on top
#: of each other (each moves by up to perturb dx / 2 along each axis)
PERTURB_MAX = 0.5


def build_scene(cls, params: dict, support: float | None = None) -> SceneSetup:
    """The scene's particles, domain and exact solution (NumPy only): ``cls.setup`` (a scene
    with wall layers sized by ``support``, the kernel's radius in spacings), then the fluid's
    seeded jitter of ``scene.perturb`` (PySPH's ``--perturb``: a fraction of dx). The one
    place a run's scene is built: the config build validates with it, the runner runs it."""
    sc = cls.setup(params, support=support) if getattr(cls, "uses_support", False) \
        else cls.setup(params)
    eps = params.get("perturb", 0.0)
    positive("scene.perturb", eps, strict=False)
    if eps > PERTURB_MAX:
        raise ValueError(f"scene.perturb={eps} must be <= {PERTURB_MAX} (a fraction of "
                         "scene.dx)")
    seed = params.get("perturb_seed", 0)
    if isinstance(seed, bool) or int(seed) != seed or seed < 0:
        raise ValueError(f"scene.perturb_seed={seed} must be an integer >= 0")
    if eps > 0:
        fluid = sc.kind == KINDS["fluid"]
        x = sc.x.copy()
        x[fluid] = jittered(x[fluid], eps, sc.dx, int(seed))
        sc.x = sc.domain.wrap(x)
    return sc


def jittered(x: np.ndarray, eps: float, dx: float, seed: int) -> np.ndarray:
    """``x + eps dx U[-1/2, 1/2]^d`` with ``numpy.random.default_rng(seed)`` (unwrapped): the
    jitter of ``scene.perturb`` (:func:`build_scene`), and of the golden API layouts under a
    nudge (scripts/make_golden.py)."""
    return x + eps * dx * np.random.default_rng(seed).uniform(-0.5, 0.5, x.shape)


def periodic_box_lattice(dx: float, dim: int, lower=-1.0, length=2.0):
    """The cell-centred lattice on the periodic box ``[lower, lower + length]^dim`` with
    ``V = dx^dim`` (``scene.dx`` must divide the box length)."""
    from taichi_sph2.particles.domain import Domain
    from taichi_sph2.particles.lattice import lattice

    n = int(round(length / dx))
    if n < 1 or abs(n * dx - length) > 1e-9:
        raise ValueError(f"scene.dx={dx} must divide the box length {length:g}")
    x = lattice([n] * dim, dx, lower=[lower] * dim)
    domain = Domain(dim, (lower,) * dim, (length,) * dim, (True,) * dim)
    v = dx
    for _ in range(dim - 1):
        v *= dx
    return x, np.full(len(x), v), domain


def scene_class(target: str) -> type:
    """The :class:`Scene` subclass a config's ``_target_`` names (``module.Class``)."""
    import importlib

    mod, _, name = str(target).rpartition(".")
    try:
        cls = getattr(importlib.import_module(mod), name)
    except (ImportError, AttributeError, ValueError) as exc:
        raise ValueError(f"scene._target_={target!r} is not an importable scene class "
                         f"({exc})") from exc
    if not (isinstance(cls, type) and issubclass(cls, Scene)):
        raise ValueError(f"scene._target_={target!r} is not a taichi_sph2 Scene class")
    return cls


def scene_classes() -> dict[str, type]:
    """Every Scene subclass in :mod:`taichi_sph2.scenes` (``module.Class`` -> class), found by
    :mod:`taichi_sph2.discovery` (a scene in a new module is picked up)."""
    from taichi_sph2.discovery import named_classes, qualified_name

    return {qualified_name(c): c for c in named_classes("taichi_sph2.scenes", Scene,
                                                        attr="Config").values()}
