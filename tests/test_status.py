"""Honest status: a flow that gained energy or speed it cannot have is ``diverged``, even
when no error passes ``output.diverge_threshold`` (docs/metrics.md §6)."""

import pytest

from taichi_sph2.analytic.taylor_green import TaylorGreen
from taichi_sph2.scenes.runner import RunSpec, _unphysical

EXACT = TaylorGreen(U=1.0, nu=1e-3, k=3.141592653589793)


def _spec(**kw):
    return RunSpec(scene="taylor_green", scene_params={}, effects={}, **kw)


@pytest.mark.parametrize("row,reason", [
    ({"ke": 1.0, "ke_exact": 1.0, "umax": 1.0}, None),
    ({"ke": 1.049, "ke_exact": 1.0, "umax": 1.0}, None),
    ({"ke": 1.051, "ke_exact": 1.0, "umax": 1.0}, "kinetic energy"),
    ({"ke": float("inf"), "ke_exact": 1.0, "umax": 1.0}, "kinetic energy"),
    ({"ke": 0.5, "ke_exact": 1.0, "umax": 3.01}, "max |u|"),
    ({"ke": 0.5, "ke_exact": 1.0, "umax": 1e63}, "max |u|"),
    ({"err_grad_vx": 1.0}, None),  # a static scene: no flow columns, nothing to check
])
def test_energy_and_speed_bounds(row, reason):
    got = _unphysical(_spec(), EXACT, row)
    assert (got is None) if reason is None else (reason in got), got


def test_bounds_follow_the_config():
    row = {"ke": 1.2, "ke_exact": 1.0, "umax": 5.0}
    assert _unphysical(_spec(energy_margin=0.25, umax_factor=6.0), EXACT, row) is None
    assert "output.umax_factor = 4" in _unphysical(_spec(energy_margin=0.25, umax_factor=4.0),
                                                  EXACT, row)


@pytest.mark.slow
def test_the_papers_dynamic_run_is_diverged_at_its_breakdown(tmp_path):
    """The paper's dynamic TGV (its scheme: fixed support, approximate projection; no
    regularization, no shifting) breaks down near t = 0.26 s: its status says so at the first
    metrics row past the breakdown, with the energy reason."""
    from helpers import run_job

    result, m = run_job(tmp_path / "run", ["scene.t_end=0.35", "output.snapshots=false",
                                           "support=fixed", "projection=approximate",
                                           "hyperviscosity=none"])
    assert result["status"] == "diverged", result["info"]
    assert 0.24 <= result["info"]["t_fail"] <= 0.3
    assert "kinetic energy" in result["info"]["reason"] or "max |u|" in result["info"]["reason"]
    assert m["t"].max() == pytest.approx(result["info"]["t_fail"])
