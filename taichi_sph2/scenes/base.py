"""Scene descriptions: the initial layout, the exact solution and the domain."""

from dataclasses import dataclass

import numpy as np

from taichi_sph2.particles.domain import Domain


@dataclass
class SceneSetup:
    x: np.ndarray
    V: np.ndarray
    domain: Domain
    exact: object
    dx: float
    t_end: float
    initial: dict  # field name -> callable(x) for fields the pipeline allocates
