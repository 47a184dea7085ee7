"""The positions' time integration (``scheme/integrator``, docs/isph.md §6.1): the
predictor-corrector's effects are second order where ``position_update`` is first, measured
against an exact trajectory, and the ISPH step places them around the step."""

import numpy as np
import pytest
from types import SimpleNamespace

from tolerances import SLOPE_TOL

OMEGA = 2.0 * np.pi   # a rigid rotation x' = omega (-y, x): exact circles


def _velocity(x):
    return OMEGA * np.stack([-x[:, 1], x[:, 0]], axis=1)


def _exact(x0, t):
    c, s = np.cos(OMEGA * t), np.sin(OMEGA * t)
    return np.stack([c * x0[:, 0] - s * x0[:, 1], s * x0[:, 0] + c * x0[:, 1]], axis=1)


def _run(integrator, dt, t_end, x0):
    """The step as the ISPH pipeline runs it, with a stand-in for the projection: the step's
    velocity is the flow's on the step's layout (the positions the operators see)."""
    from taichi_sph2.effects.base import ParticleState
    from taichi_sph2.effects.position_update import PositionUpdate

    state = ParticleState(len(x0), 2)
    state["x"], state["u"] = x0.copy(), _velocity(x0)
    ctx = SimpleNamespace(dt=dt, wrap=lambda x: x)
    head, tail = (integrator.head(), integrator.tail()) if integrator else ([], [PositionUpdate()])
    for _ in range(int(round(t_end / dt))):
        for e in head:
            e.apply(state, ctx)
        state["u"] = _velocity(state["x"])          # "projection" on the current layout
        for e in tail:
            e.apply(state, ctx)
    return state["x"]


@pytest.mark.parametrize("name,order", [("euler", 1.0), ("predictor_corrector", 2.0)])
def test_the_positions_converge_at_their_order(name, order):
    from taichi_sph2.effects.predictor_corrector import PredictorCorrector

    rng = np.random.default_rng(3)
    x0 = rng.uniform(-1, 1, (20, 2))
    dts = [1e-2, 5e-3, 2.5e-3]
    err = [np.abs(_run(PredictorCorrector() if name != "euler" else None, dt, 0.5, x0)
                  - _exact(x0, 0.5)).max() for dt in dts]
    slopes = np.diff(np.log(err)) / np.diff(np.log(dts))
    assert np.all(np.abs(slopes - order) < SLOPE_TOL), (name, slopes, err)


def test_walls_stay_and_correct_needs_its_predict():
    from taichi_sph2.effects.base import ParticleState
    from taichi_sph2.effects.predictor_corrector import Correct, Predict, PredictorCorrector

    state = ParticleState(3, 2, kind=[0, 1, 0])
    x0 = np.array([[0.1, 0.2], [0.5, 0.5], [0.3, 0.9]])
    state["x"], state["u"] = x0.copy(), np.ones((3, 2))
    ctx = SimpleNamespace(dt=0.1, wrap=lambda x: x)
    pc = PredictorCorrector()
    (pred,), (corr,) = pc.head(), pc.tail()
    pred.apply(state, ctx)
    np.testing.assert_array_equal(state["x"][1], x0[1])
    state["u"] = np.full((3, 2), 3.0)
    corr.apply(state, ctx)
    np.testing.assert_allclose(state["x"][[0, 2]], x0[[0, 2]] + 0.1 * 2.0)   # (1 + 3) / 2
    np.testing.assert_array_equal(state["x"][1], x0[1])
    with pytest.raises(RuntimeError, match="without predict"):
        Correct(Predict()).apply(state, ctx)


def test_the_isph_step_places_the_predictor_first_and_the_corrector_before_shifting():
    from helpers import compose_cfg

    from taichi_sph2.config.build import build_spec
    from taichi_sph2.simulation.runner import _setup

    spec, _ = build_spec(compose_cfg(["scheme=shifted", "scheme/integrator=predictor_corrector",
                                      "debug=tiny"]))
    names = [e.name for e in spec.scheme.pipeline(_setup(spec))]
    assert names[0] == "predict" and names[-2:] == ["correct", "shifting"], names
    assert "position_update" not in names
    spec, _ = build_spec(compose_cfg(["scheme=paper", "debug=tiny"]))
    names = [e.name for e in spec.scheme.pipeline(_setup(spec))]
    assert names[-1] == "position_update" and "predict" not in names, names


@pytest.mark.slow   # two runs (10 s): the default tier keeps its 3 minutes
def test_the_predictor_removes_the_time_level_offset_of_err_u(tmp_path):
    """Issue #38: ERR u measures u^{n+1} at x^{n+1}; ``position_update`` computes it on x^n,
    an offset of about 2.25 dt in ERR u (BENCHMARKS.md §23) that the predictor removes: on
    the tiny Taylor-Green run (5 steps of 1e-3 s) ERR u falls from 2.2e-3 to about 1e-5."""
    from helpers import run_job

    _, m0 = run_job(tmp_path / "euler", ["debug=tiny"])
    _, m1 = run_job(tmp_path / "pc", ["debug=tiny", "scheme/integrator=predictor_corrector"])
    assert m0["err_u"].iloc[-1] > 1e-3
    assert m1["err_u"].iloc[-1] < m0["err_u"].iloc[-1] / 20
