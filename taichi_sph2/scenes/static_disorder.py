"""``static_disorder``: a frozen n x n lattice on the periodic unit square perturbed by
``eps dx U[-1/2, 1/2]^2`` (seeded) and an analytic field (docs/metrics.md §3.1): one evaluation at
t = 0 for operator studies and convergence sweeps (``scene.n=20,40,80``)."""

from dataclasses import dataclass

import numpy as np

from taichi_sph2.analytic.fields import FIELDS
from taichi_sph2.particles.lattice import perturbed_lattice
from taichi_sph2.scenes.base import Scene, SceneConf, SceneSetup, positive


@dataclass
class StaticDisorderConf(SceneConf):
    _target_: str = "taichi_sph2.scenes.static_disorder.StaticDisorder"
    name: str = "static_disorder"
    n: int = 40  # [particles per axis]
    eps: float = 0.3  # [dx]
    seed: int = 0
    field: str = "sin"
    k: float = 2 * np.pi  # [1/m] (sin field)
    t_end: float = 0.0  # [s] one evaluation at t = 0


class StaticDisorder(Scene):
    Config = StaticDisorderConf
    dim = 2

    @classmethod
    def setup(cls, cfg: dict) -> SceneSetup:
        from taichi_sph2.particles.domain import Domain

        n = int(cfg["n"])
        if n < 5:
            raise ValueError(f"scene.n={n} must be >= 5")
        positive("scene.k", cfg["k"])
        dx = 1.0 / n
        field = cfg.get("field", "sin")
        if field not in FIELDS:
            raise ValueError(f"scene.field={field!r} is not one of {sorted(FIELDS)}")
        eps = float(cfg.get("eps", 0.3))
        if not 0.0 <= eps <= 1.0:
            raise ValueError(f"scene.eps={eps} must lie in [0, 1]")
        domain = Domain(2, (0.0, 0.0), (1.0, 1.0), (True, True))
        x = domain.wrap(perturbed_lattice([n, n], dx, eps, seed=int(cfg.get("seed", 0))))
        kw = {"k": float(cfg["k"])} if field == "sin" and "k" in cfg else {}
        return SceneSetup(x=x, V=np.full(len(x), dx * dx), domain=domain,
                          exact=FIELDS[field](**kw), dx=dx, t_end=0.0, initial={})
