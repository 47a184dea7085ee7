"""The number a run returns to a Hydra sweeper (e.g. ``hydra/sweeper=optuna``): one metrics
column, reduced over the run's metrics rows (docs/metrics.md §5, the columns).

    objective.metric   a metrics.csv column (default err_grad_vx)
    objective.t        [s] only rows with t <= objective.t count (null: every row); with
                       reduce=last the value at the last such row
    objective.reduce   last | max | mean
    objective.penalty  returned for a run that is not ok, or has no finite value: finite, so
                       a sweeper ranks such runs last instead of stopping on a NaN

NumPy only; the job calls :func:`objective` with the rows it wrote.
"""

from dataclasses import dataclass

import numpy as np

REDUCTIONS = ("last", "max", "mean")


@dataclass
class Objective:
    metric: str = "err_grad_vx"
    t: float | None = None
    reduce: str = "last"
    penalty: float = 1.0e6

    def validate(self) -> None:
        if self.reduce not in REDUCTIONS:
            raise ValueError(f"objective.reduce={self.reduce!r} is not one of {REDUCTIONS}")
        if self.t is not None and not (np.isfinite(self.t) and self.t >= 0):
            raise ValueError(f"objective.t={self.t} must be >= 0 or null")
        if not np.isfinite(self.penalty):
            raise ValueError(f"objective.penalty={self.penalty} must be finite")
        if not self.metric:
            raise ValueError("objective.metric must name a metrics.csv column")

    def __call__(self, status: str, rows: list[dict]) -> float:
        """The objective of a run with ``status`` and these metrics rows (in time order)."""
        if status != "ok":
            return float(self.penalty)
        vals = [r[self.metric] for r in rows if r.get(self.metric) is not None
                and (self.t is None or r["t"] <= self.t + 1e-12)]
        vals = np.asarray(vals, dtype=float)
        if vals.size == 0 or not np.all(np.isfinite(vals)):
            return float(self.penalty)
        value = {"last": vals[-1], "max": vals.max(), "mean": vals.mean()}[self.reduce]
        return float(value)
