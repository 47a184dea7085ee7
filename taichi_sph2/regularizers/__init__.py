"""Regularizers of the moment-matrix inverse problem, one file per method (formulation.md §6-8).

``make_regularizer(name, dim, **options)`` is the registry used by the API and the config.
"""

from taichi_sph2.regularizers.base import Regularizer
from taichi_sph2.regularizers.adaptive import AdaptiveBayes
from taichi_sph2.regularizers.conditioning import ConditioningRidge
from taichi_sph2.regularizers.det_blend import DeterminantBlend
from taichi_sph2.regularizers.evidence import EvidenceMaximisation
from taichi_sph2.regularizers.fixed import FixedRidge
from taichi_sph2.regularizers.gcv import GeneralisedCrossValidation
from taichi_sph2.regularizers.hybrid import HybridConditioningGCV
from taichi_sph2.regularizers.kalman import KalmanHistory
from taichi_sph2.regularizers.none import NoRegularization
from taichi_sph2.regularizers.tsvd import TruncatedSVD

REGULARIZERS: dict[str, type[Regularizer]] = {
    cls.name: cls
    for cls in (NoRegularization, FixedRidge, AdaptiveBayes, KalmanHistory, TruncatedSVD,
                DeterminantBlend, EvidenceMaximisation, GeneralisedCrossValidation,
                ConditioningRidge, HybridConditioningGCV)
}


def make_regularizer(name: str, dim: int, **options) -> Regularizer:
    if name not in REGULARIZERS:
        raise ValueError(f"regularizer={name!r} is not one of {sorted(REGULARIZERS)}")
    return REGULARIZERS[name](dim, **options)


__all__ = ["REGULARIZERS", "Regularizer", "make_regularizer"]
