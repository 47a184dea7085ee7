"""``predictor_corrector``: second-order positions for the ISPH step (Cummins & Rudman 1999,
J. Comput. Phys. 152, 584-607, §3; Lind, Xu, Stansby & Rogers 2012, J. Comput. Phys. 231,
1499-1523, §2.2; docs/isph.md §6.1). The step's operators act on the predicted layout

    x*      = x^n + dt u^n                                  (``predict``, first effect)

and the positions move with the mean of the old and the new velocity

    x^{n+1} = x^n + dt (u^n + u^{n+1}) / 2                  (``correct``, last but shifting)

(the trapezoidal rule, where ``position_update``'s ``x^{n+1} = x^n + dt u^{n+1}`` is first
order: it carries each velocity to a layout it was not computed on, BENCHMARKS.md §23). Fluid
particles only (walls are fixed); positions wrapped into the periodic box. The two effects keep
``x^n`` and ``u^n`` for the length of one step only: a checkpoint (at the start of a step)
holds nothing of theirs.

The scheme part ``scheme/integrator=predictor_corrector`` makes both; ``scheme/integrator=euler``
(every preset's default) keeps ``position_update``.
"""

import numpy as np

from taichi_sph2.effects.base import Effect
from taichi_sph2.particles.kinds import KINDS

FLUID = KINDS["fluid"]


class Predict(Effect):
    """``x* = x^n + dt u^n``: the layout of the step's operators (module docstring)."""

    name = "predict"
    reads = ("x", "u")
    writes = ("x",)

    def __init__(self):
        self.x_n = self.u_n = None

    def apply(self, state, ctx):
        fluid = state["kind"] == FLUID
        self.x_n, self.u_n = state["x"].copy(), state["u"].copy()
        x = self.x_n.copy()
        x[fluid] += ctx.dt * self.u_n[fluid]
        state["x"] = ctx.wrap(x)


class Correct(Effect):
    """``x^{n+1} = x^n + dt (u^n + u^{n+1}) / 2`` with the ``x^n``, ``u^n`` that ``predict``
    kept this step (module docstring)."""

    name = "correct"
    reads = ("x", "u")
    writes = ("x",)

    def __init__(self, predict: Predict):
        self.predict = predict

    def apply(self, state, ctx):
        p = self.predict
        if p.x_n is None:
            raise RuntimeError("correct ran without predict in the same step")
        fluid = state["kind"] == FLUID
        x = p.x_n.copy()
        x[fluid] += 0.5 * ctx.dt * (p.u_n[fluid] + state["u"][fluid])
        state["x"] = ctx.wrap(x)
        p.x_n = p.u_n = None


class PredictorCorrector:
    """The scheme part (``scheme/integrator=predictor_corrector``): ``head()`` runs first in
    the step, ``tail()`` in place of ``position_update``."""

    name = "predictor_corrector"

    def __init__(self):
        self._predict = Predict()

    def head(self) -> list:
        return [self._predict]

    def tail(self) -> list:
        return [Correct(self._predict)]

