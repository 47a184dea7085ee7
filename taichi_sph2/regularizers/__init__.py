"""Regularizers of the moment-matrix inverse problem, one file per method (formulation.md §6-8).

``make_regularizer(name, dim, **options)`` is the registry used by the API and the config.
"""

from taichi_sph2.regularizers.base import Regularizer
from taichi_sph2.regularizers.none import NoRegularization

REGULARIZERS: dict[str, type[Regularizer]] = {
    cls.name: cls for cls in (NoRegularization,)
}


def make_regularizer(name: str, dim: int, **options) -> Regularizer:
    if name not in REGULARIZERS:
        raise ValueError(f"regularizer={name!r} is not one of {sorted(REGULARIZERS)}")
    return REGULARIZERS[name](dim, **options)


__all__ = ["REGULARIZERS", "Regularizer", "make_regularizer"]
