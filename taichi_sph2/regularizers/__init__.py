"""Regularizers of the moment-matrix inverse problem, one file per method (docs/regularizers.md).

``make_regularizer(name, dim, **options)`` is the registry used by the API and the config.
Every module of this package is imported here, and a policy class that declares a ``name``
registers itself (docs/regularizers.md §1.7): adding a regularizer is a new file plus its
``conf/regularizer/<name>.yaml``.

``adaptive`` is the automatic choice of the regularization and takes a ``rule`` (issue #9,
docs/automatic_regularizer.md):

* ``kalman`` (default, the oracle study's winner): the appendix's local-level filter
  (:class:`~taichi_sph2.regularizers.kalman.KalmanHistory`, decoupled variant, prior_var 0.01);
* ``paper``: the paper's memoryless lambda_i = ||H_i - H0||_F^2 / n (seed eq. (9),
  :class:`~taichi_sph2.regularizers.adaptive.AdaptiveBayes`);
* ``conditioning``: the best memoryless rule of the study, lambda from sigma_min(M_i)
  (:class:`~taichi_sph2.regularizers.conditioning.ConditioningRidge`).

The other options are those of the rule's class; ``kalman`` and ``conditioning`` stay
available under their own names as well.
"""

from taichi_sph2.regularizers.base import REGISTRY, Regularizer
from taichi_sph2.regularizers.adaptive import AdaptiveBayes
from taichi_sph2.regularizers.conditioning import ConditioningRidge
from taichi_sph2.regularizers.det_blend import DeterminantBlend
from taichi_sph2.regularizers.evidence import EvidenceMaximisation
from taichi_sph2.regularizers.evidence_pooled import PooledEvidence
from taichi_sph2.regularizers.fixed import FixedRidge
from taichi_sph2.regularizers.gcv import GeneralisedCrossValidation
from taichi_sph2.regularizers.hybrid import HybridConditioningGCV
from taichi_sph2.regularizers.kalman import KalmanHistory
from taichi_sph2.regularizers.none import NoRegularization
from taichi_sph2.regularizers.tsvd import TruncatedSVD


def _discover() -> None:
    """Import every module of this package: a policy in a new file registers itself."""
    import importlib
    import pkgutil

    for mod in pkgutil.iter_modules(__path__):
        importlib.import_module(f"{__name__}.{mod.name}")


_discover()
REGULARIZERS: dict[str, type[Regularizer]] = {
    cls.name: cls
    for cls in (NoRegularization, FixedRidge, AdaptiveBayes, KalmanHistory, TruncatedSVD,
                DeterminantBlend, EvidenceMaximisation, PooledEvidence, GeneralisedCrossValidation,
                ConditioningRidge, HybridConditioningGCV)
}
REGULARIZERS.update({k: v for k, v in REGISTRY.items() if k not in REGULARIZERS})


#: ``regularizer=adaptive rule=...`` (issue #9)
ADAPTIVE_RULES: dict[str, type[Regularizer]] = {
    "kalman": KalmanHistory, "paper": AdaptiveBayes, "conditioning": ConditioningRidge,
}
DEFAULT_ADAPTIVE_RULE = "kalman"


def _rule(options: dict | None) -> str:
    rule = (options or {}).get("rule") or DEFAULT_ADAPTIVE_RULE
    if rule not in ADAPTIVE_RULES:
        raise ValueError(f"regularizer.rule={rule!r} is not one of {sorted(ADAPTIVE_RULES)}")
    return rule


def regularizer_class(name: str, options: dict | None = None) -> type[Regularizer]:
    """The class ``make_regularizer(name, ..., **options)`` builds (``adaptive`` resolves its
    ``rule``); raises a ValueError naming the key and the allowed values."""
    REGULARIZERS.update({k: v for k, v in REGISTRY.items() if k not in REGULARIZERS})
    if name not in REGULARIZERS:
        raise ValueError(f"regularizer={name!r} is not one of {sorted(REGULARIZERS)}")
    return ADAPTIVE_RULES[_rule(options)] if name == "adaptive" else REGULARIZERS[name]


def make_regularizer(name: str, dim: int, **options) -> Regularizer:
    """Build ``name`` with its options; each class rejects options it does not know (a
    ``rule`` outside ``adaptive`` included), naming them and the allowed ones."""
    cls = regularizer_class(name, options)
    if name != "adaptive":
        return cls(dim, **options)
    rule = _rule(options)
    options.pop("rule", None)
    try:
        return cls(dim, **options)
    except ValueError as exc:
        raise ValueError(f"regularizer=adaptive (rule={rule!r}): {exc}") from exc


__all__ = ["ADAPTIVE_RULES", "DEFAULT_ADAPTIVE_RULE", "REGULARIZERS", "Regularizer",
           "make_regularizer", "regularizer_class"]
