"""Scenes and effects: the PPE converges at O(h^2), a short dynamic TGV conserves what it
should, the kinematic TGV matches an independent computation, and effects the scene does not
name are neither computed, compiled nor allocated."""

import json
import subprocess
import sys

import numpy as np
import pytest

from helpers import compose_cfg, run_job
from tolerances import REFERENCE_REL, REORDER_PRESSURE_ABS, REORDER_REL, REORDER_ROUNDOFF_REL
from taichi_sph2.effects import make_effect
from taichi_sph2.effects.base import ParticleState, Pipeline, StepContext
from taichi_sph2.operators.service import Operators
from taichi_sph2.particles.domain import Domain
from taichi_sph2.particles.lattice import perturbed_lattice


def _project(n, eps=0.3, rtol=1e-11):
    """Run the ``pressure_projection`` effect on u* = (dt / rho) grad p_ex, p_ex = sin(kx)
    sin(ky) on a perturbed periodic lattice: it solves <lap p> = rho/dt <div u*> (~ lap p_ex)
    with its bordered BiCGSTAB (docs/isph.md §4), so p -> p_ex as h -> 0."""
    dx = 1.0 / n
    dom = Domain(2, (0.0, 0.0), (1.0, 1.0), (True, True))
    x = dom.wrap(perturbed_lattice([n, n], dx, eps, seed=n))
    k = 2 * np.pi
    p_ex = np.sin(k * x[:, 0]) * np.sin(k * x[:, 1])
    grad = k * np.stack([np.cos(k * x[:, 0]) * np.sin(k * x[:, 1]),
                         np.sin(k * x[:, 0]) * np.cos(k * x[:, 1])], 1)
    V = np.full(len(x), dx * dx)
    ops = Operators(2, "wendland_c2", "none", {}, 1.2 * dx, dx, dom)
    ops.update(x, V)
    state = ParticleState(len(x), 2)
    state["x"], state["V"] = x, V
    eff = make_effect("pressure_projection", rho=2.0, rtol=rtol, maxiter=3000, warm_start="none")
    ctx = StepContext(dt=0.5, ops=ops)
    eff.setup(state, ctx)
    state["u_star"] = ctx.dt / 2.0 * grad
    eff.apply(state, ctx)
    assert ctx.records["ppe_converged"]
    return dom, x, V, p_ex, state, ops


def _rel_error(p, p_ex):
    e = (p - p.mean()) - (p_ex - p_ex.mean())
    return float(np.sqrt(np.mean(e**2) / np.mean(p_ex**2)))


def test_manufactured_poisson_converges_at_second_order():
    """The projection's pressure for u* = grad p_ex converges to p_ex at O(h^2) on a
    disordered layout (docs/metrics.md §7.2: 7.9e-3 -> 2.0e-3 with the exact
    right-hand side; ~7.7e-3 -> 1.9e-3 here, where the divergence is the SPH(2) one)."""
    e32, e64 = (_rel_error(s["p"], p_ex) for _, _, _, p_ex, s, _ in (_project(32), _project(64)))
    assert np.log2(e32 / e64) > 1.75
    assert e64 < 5e-3


def test_projection_solves_the_bordered_system_of_an_independent_dense_laplacian():
    """The effect's p against numpy: the SPH(2) Laplacian matrix built column by column from
    the NumPy reference operators (reference_operators on the unit vectors), the divergence
    from the reference too, and the bordered system [K 1; V^T 0] [p; mu] = [rho/dt div; 0]
    solved densely."""
    from taichi_sph2.operators.reference import reference_operators

    dom, x, V, _, state, ops = _project(16)
    N = len(x)
    ref = reference_operators(x, np.eye(N), V, ops.h, dom)
    K = ref["lap"]  # K[i, j] = <lap e_j>_i
    assert np.allclose(K @ np.ones(N), 0.0, atol=1e-9 * np.abs(K).max())
    div = np.einsum("iaa->i", reference_operators(x, state["u_star"], V, ops.h, dom)["g2"])
    assert np.allclose(state["div_u_star"], div, rtol=0, atol=REFERENCE_REL * np.abs(div).max())
    B = np.block([[K, np.ones((N, 1))], [V[None, :], np.zeros((1, 1))]])
    z = np.linalg.solve(B, np.append(2.0 / 0.5 * div, 0.0))
    p = z[:N] - z[:N].mean()
    assert np.abs(p).max() > 0.1
    assert np.allclose(state["p"], p, rtol=0, atol=1e-8 * np.abs(p).max())


def test_short_dynamic_tgv_keeps_divergence_small_and_follows_energy_decay(tmp_path):
    result, m = run_job(tmp_path, ["scene.dx=0.1", "scene.t_end=0.05",
                                   "output.output_times=[0.05]"])
    assert result["status"] == "ok"
    last = m.iloc[-1]
    assert abs(last["ke"] / last["ke_exact"] - 1) < 5e-3
    assert last["err_u"] < 0.02 and last["linf"] < 0.02
    assert m["ppe_converged"].all()
    # |div u*| is the one-step divergence the projection removes: O(dt U k^2 dx^2) scale
    assert m["div_u_star_max"].max() < 0.1


def test_kinematic_tgv_matches_an_independent_computation(tmp_path):
    """Advect the lattice with an independent RK4 here, apply the NumPy reference operators at
    t = 0.2 and compare with the run's metrics.csv row."""
    from taichi_sph2.analytic.taylor_green import TaylorGreen
    from taichi_sph2.metrics.errors import rel_l2
    from taichi_sph2.operators.reference import reference_operators
    from taichi_sph2.particles.lattice import lattice

    result, m = run_job(tmp_path, ["scene=taylor_green_kinematic", "scene.dx=0.1",
                                   "scene.t_end=0.2", "output.output_times=[0.2]"])
    assert result["status"] == "ok"
    tg = TaylorGreen()
    x = lattice([20, 20], 0.1, lower=[-1, -1])
    dt = 1e-3
    for s in range(200):
        t = s * dt
        k1 = tg.velocity(x, t)
        k2 = tg.velocity(x + dt / 2 * k1, t + dt / 2)
        k3 = tg.velocity(x + dt / 2 * k2, t + dt / 2)
        k4 = tg.velocity(x + dt * k3, t + dt)
        x = x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    dom = Domain(2, (-1.0, -1.0), (2.0, 2.0), (True, True))
    x = dom.wrap(x)
    ref = reference_operators(x, tg.velocity(x, 0.2)[:, 0], np.full(400, 0.01), 0.12, dom)
    row = m[np.isclose(m["t"], 0.2)].iloc[0]
    assert np.isclose(row["err_grad_vx"], rel_l2(ref["g2"][:, :, 0], tg.grad_u(x, 0.2)), rtol=1e-8)
    assert np.isclose(row["err_lap_vx"], rel_l2(ref["lap"][:, 0], tg.laplacian_u(x, 0.2)), rtol=1e-8)
    assert np.isclose(row["err_grad1_vx"], rel_l2(ref["g1"][:, :, 0], tg.grad_u(x, 0.2)), rtol=1e-8)


@pytest.mark.slow   # default tier under 3 min on the 2-core machine (tiering of 2026-12-22)
def test_kinematic_scene_neither_allocates_nor_compiles_pressure(tmp_path):
    code = f"""
import json, sys
sys.path.insert(0, {str(__import__('pathlib').Path(__file__).parent)!r})
from helpers import run_job
from taichi_sph2.operators.laplacian_matrix import PressureKernels
from taichi_sph2.effects.shifting import ShiftingKernel
from taichi_sph2.operators.sph2 import SPH2Engine
result, m = run_job({str(tmp_path)!r}, ["scene=taylor_green_kinematic", "debug=tiny"])
print(json.dumps({{
    "ppe": len(PressureKernels.laplacian_coefficients._primal.compiled_kernels),
    "shift": len(ShiftingKernel.shifting_displacement._primal.compiled_kernels),
    "fields": len(SPH2Engine.fields._primal.compiled_kernels),
    "allocated": result["info"]["allocated_fields"],
    "reg_state": result["info"]["regularizer_state"],
    "pipeline": [e["name"] for e in result["info"]["pipeline"]],
}}))
"""
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    info = json.loads(out.stdout.strip().splitlines()[-1])
    assert info["ppe"] == 0 and info["shift"] == 0 and info["fields"] >= 1
    assert not {"p", "u_star", "grad_p", "div_u_star"} & set(info["allocated"])
    assert info["reg_state"] == []
    assert info["pipeline"] == ["layout", "exact_operators", "exact_advection"]
    assert json.loads((tmp_path / "pipeline.json").read_text())["allocated_fields"] == info["allocated"]


def test_kalman_run_allocates_its_state_and_dynamic_run_lists_pressure(tmp_path):
    result, _ = run_job(tmp_path / "k", ["scene=taylor_green_kinematic", "debug=tiny",
                                         "regularizer=kalman"])
    assert result["info"]["regularizer_state"] == ["kalman.P", "kalman.mean[u]"]
    result, _ = run_job(tmp_path / "d", ["debug=tiny"])
    assert {"p", "u_star", "grad_p"} <= set(result["info"]["allocated_fields"])


def test_pipeline_rejects_an_effect_reading_an_unwritten_field():
    effects = [make_effect("layout"), make_effect("pressure_correction")]
    with pytest.raises(ValueError, match="'pressure_correction' reads 'u_star'.*writers: none"):
        Pipeline(effects, provided=("x", "V"))


def test_static_disorder_scene_reports_operator_errors(tmp_path):
    result, m = run_job(tmp_path, ["scene=static_disorder", "scene.n=20", "scene.eps=0.3"])
    assert result["status"] == "ok" and len(m) == 1
    assert 1e-3 < m["err_grad_vx"].iloc[0] < 0.1
    assert "p" not in result["info"]["allocated_fields"]


@pytest.mark.slow   # default tier under 3 min on the 2-core machine (tiering of 2026-12-22)
def test_bad_config_is_rejected_before_any_work(tmp_path):
    from taichi_sph2.config.build import build_spec

    from hydra.errors import HydraException

    # a value a constructor refuses: one line naming the config key
    for ov, match in [(["regularizer=fixed", "regularizer.lam=-1"], r"^regularizer\.lam=-1"),
                      (["scene.dx=-0.1"], r"^scene\.dx=-0\.1"),
                      (["runtime.arch=tpu"], r"^runtime\.arch='tpu' is not one of"),
                      (["time.mode=adaptive"], r"^time\.mode='adaptive' is not one of"),
                      (["scheme/reorder=cells", "scheme.reorder.every=0"],
                       r"^scheme\.reorder\.every=0 must be >= 1"),
                      (["scheme.layout_diagnostics=x"], r"^scheme\.layout_diagnostics='x'"),
                      (["scheme=accurate", "scheme.projection.solver=x"],
                       r"^scheme\.projection\.solver='x' is not one of"),
                      (["regularizer=kalman", "regularizer.tau=-1"], r"^regularizer\.tau=-1")]:
        with pytest.raises(ValueError, match=match):
            build_spec(compose_cfg(ov))
    # an option that does not exist, a key the chosen class does not take: composition fails
    for ov, match in [(["kernel=gauss"], "kernel/gauss"),
                      (["regularizer=kalman", "regularizer.rule=oracle"], "regularizer.rule"),
                      (["regularizer=none", "regularizer.lam=1"], "regularizer.lam")]:
        with pytest.raises(HydraException, match=match):
            compose_cfg(ov)
    assert not any(tmp_path.iterdir())


def test_pipeline_rejects_reading_a_field_only_a_later_effect_writes():
    effects = [make_effect("layout"), make_effect("pressure_correction"), make_effect("viscosity"),
               make_effect("pressure_projection")]
    with pytest.raises(ValueError, match="'pressure_correction' reads 'u_star'.*writers: \\['viscosity'\\]"):
        Pipeline(effects, provided=("x", "V", "u"))


def test_kinematic_tgv_reproduces_the_reference_surrogate_numbers(tmp_path):
    """docs/metrics.md §7.3 (checked there with an independent NumPy script): in the
    kinematic surrogate (dx = 0.05, h = 1.2 dx, k = pi) max kappa(M) grows 17 -> 2.3e3 -> 1.1e5
    at t = 0.2, 0.29, 0.4, and at t = 0.2 the FI Laplacian error is 5.8e-3 against 1.9e-2 for
    the adaptive lambda with the zero prior. Two significant digits are quoted there."""
    common = ["scene=taylor_green_kinematic", "scene.t_end=0.4", "output.output_times=[0.2,0.29,0.4]",
              "output.snapshots=false"]
    _, fi = run_job(tmp_path / "fi", common)
    _, ad = run_job(tmp_path / "ad", common + ["regularizer=adaptive_paper"])

    def at(m, t, col):
        return float(m[np.isclose(m["t"], t)][col].iloc[0])

    for t, kappa in ((0.2, 17.0), (0.29, 2.3e3), (0.4, 1.1e5)):
        assert at(fi, t, "cond_max") == pytest.approx(kappa, rel=0.06)
    assert at(fi, 0.2, "err_lap_vx") == pytest.approx(5.8e-3, rel=0.03)
    assert at(ad, 0.2, "err_lap_vx") == pytest.approx(1.9e-2, rel=0.03)


@pytest.mark.parametrize("scene,reg", [("taylor_green_kinematic", "kalman"),
                                       # slow: default tier under 3 min (tiering of 2026-12-22)
                                       pytest.param("taylor_green", "kalman", marks=pytest.mark.slow),
                                       ("taylor_green_shifted", "none")])
def test_reordering_particles_changes_nothing_but_round_off(tmp_path, scene, reg):
    """``reorder`` sorts by cell every 2 steps (here first, while the lattice order is not the
    cell order): the state, the Kalman history and the PPE's warm start follow the
    particles, so every error metric equals that of the run without it to round-off."""
    common = [f"scene={scene}", f"regularizer={reg}", "scene.dx=0.1", "scene.t_end=0.02",
              "output.metrics_every=0.005", "output.output_times=[0.02]"]
    _, ref = run_job(tmp_path / "ref", common)
    res, m = run_job(tmp_path / "re", common + ["scheme/reorder=cells", "scheme.reorder.every=2",
                                                 "scheme.reorder.cell=0.5"])
    assert res["status"] == "ok"
    assert [p["name"] for p in res["info"]["pipeline"]][0] == "reorder"
    assert m["n_reorders"].max() >= 1
    cols = [c for c in ref.columns if c.startswith(("err_", "div_", "ke"))]
    assert cols
    kinematic = scene.endswith("kinematic")
    rtol = REORDER_ROUNDOFF_REL if kinematic else REORDER_REL
    for c in cols:
        atol = 1e-13 if kinematic or not c.startswith("err_") else REORDER_PRESSURE_ABS
        assert np.allclose(m[c], ref[c], rtol=rtol, atol=atol), c
    snaps = sorted((tmp_path / "re" / "snapshots").glob("*.npz"))
    if snaps:  # identity kept: ids are a permutation, positions follow them
        z, zr = np.load(snaps[-1]), np.load(sorted((tmp_path / "ref" / "snapshots").glob("*.npz"))[-1])
        assert sorted(z["ids"]) == list(range(len(z["ids"])))
        assert np.allclose(z["x"][np.argsort(z["ids"])], zr["x"][np.argsort(zr["ids"])], atol=1e-12)


@pytest.mark.parametrize("scene,reg", [("taylor_green_kinematic", "kalman_ungated"),
                                       ("taylor_green", "kalman_ungated")])
def test_a_mid_run_permutation_is_followed_by_every_particle_array(scene, reg):
    """A random permutation of the particles in the middle of a run (through the pipeline's
    ``permute``, what ``reorder`` calls) leaves every particle's trajectory and operators
    unchanged: the state, the Kalman covariance and means, and the PPE's warm start follow.
    (The ungated filter: the gated one is the full inverse on these early, well-conditioned
    stencils, where a lost history would go unnoticed; a lost warm start shows in the PPE
    iteration count.)"""
    from taichi_sph2.config.build import build_spec
    from taichi_sph2.simulation.runner import build

    spec, _ = build_spec(compose_cfg([f"scene={scene}", f"regularizer={reg}", "scene.dx=0.1"]))

    def advance(permute_at=None):
        sc, state, pipeline, ctx = build(spec)
        iters = []
        for step in range(8):
            ctx.t, ctx.step, ctx.is_sample_step = step * ctx.dt, step, True
            ctx.records = {}
            if step == permute_at:
                ctx.permute(np.random.default_rng(3).permutation(len(state["x"])))
            pipeline.run(state, ctx)
            iters.append(ctx.records.get("ppe_iterations", 0))
        order = np.argsort(state["ids"])
        return {k: state[k][order] for k in ("x", "grad_u", "lap_u") if k in state}, iters

    (ref, it_ref), (got, it_got) = advance(), advance(permute_at=4)
    rtol = REORDER_ROUNDOFF_REL if scene.endswith("kinematic") else REORDER_REL
    for k in ref:
        assert np.allclose(got[k], ref[k], rtol=rtol, atol=REORDER_ROUNDOFF_REL * np.abs(ref[k]).max()), k
    assert all(abs(a - b) <= 1 for a, b in zip(it_got, it_ref)), (it_got, it_ref)


def test_a_second_layout_in_a_step_does_not_advance_the_kalman_history():
    """Shifting rebuilds the layout within a step: with ``advance_history=False`` and
    ``commit=False`` the stored covariance and mean stay those of the step's first layout,
    while the second evaluation still uses the mean as its prior (x != K y)."""
    dx = 1.0 / 24
    dom = Domain(2, (0.0, 0.0), (1.0, 1.0), (True, True))
    x = dom.wrap(perturbed_lattice([24, 24], dx, 0.45, seed=2))
    V = np.full(len(x), dx * dx)
    u = np.stack([np.sin(2 * np.pi * x[:, 0]), np.cos(2 * np.pi * x[:, 1])], 1)
    ops = Operators(2, "wendland_c2", "kalman", {"tau": np.inf}, 1.2 * dx, dx, dom)
    for _ in range(2):  # initialise, then one filtered step
        ops.update(x, V)
        ops.apply(u, group="u")
    P, mean = ops.reg.P.copy(), ops.reg.means["u"].copy()
    moved = dom.wrap(x + 0.05 * dx * np.sin(9 * x))
    ops.update(moved, V, advance_history=False)
    out = ops.apply(u, group="u", commit=False)
    assert np.array_equal(ops.reg.P, P) and np.array_equal(ops.reg.means["u"], mean)
    Ky = np.einsum("iab,ikb->ika", ops.layout["R"], out["y"])
    assert np.abs(out["x"] - Ky).max() > 1e-6 * np.abs(out["x"]).max()  # the prior entered
    ops.update(moved, V)  # the next step's layout advances it again
    assert not np.array_equal(ops.reg.P, P)


# --- scenes as classes, observers, phases, the 3D ABC flow (issue #15) ----------------------

def _finite_numbers(m):
    num = m.select_dtypes("number")
    return [c for c in num if not np.all(np.isfinite(num[c]))]


@pytest.mark.parametrize("scene", ["abc_flow_kinematic", "abc_flow"])
def test_abc_flow_tiny_runs_in_3d_with_finite_metrics(tmp_path, scene):
    """debug=tiny: 8^3 particles in 3D, every metrics row finite, the 3D Hessian columns there,
    the operator errors those of a sound run (TINY_ERR_MAX_3D) and snapshots in 3D."""
    from tolerances import TINY_ERR_MAX_3D

    result, m = run_job(tmp_path, [f"scene={scene}", "debug=tiny"])
    assert result["status"] == "ok", result["info"]
    assert result["info"]["n_particles"] == 512 and len(m) == 6
    assert not _finite_numbers(m)
    assert {"err_x_zz", "err_x_2yz", "err_x_2zx", "cond_max"} <= set(m.columns)
    for c in ("err_grad_vx", "err_lap_vx", "err_x_yy", "err_x_zz"):
        assert 1e-4 < m[c].max() < TINY_ERR_MAX_3D, c
    if scene == "abc_flow":
        assert m["ppe_converged"].all() and m["err_u"].max() < 0.01
    snap = np.load(sorted((tmp_path / "snapshots").glob("*.npz"))[-1])
    assert snap["x"].shape == (512, 3) and snap["e_x"].shape == (512, 6)


def test_abc_kinematic_row_matches_an_independent_computation(tmp_path):
    """At t = 0 the run's operator errors equal those of the NumPy reference operators on
    the same 3D lattice against the exact ABC derivatives (a wrong dimension, H0 or exact
    derivative in the run would differ)."""
    from taichi_sph2.analytic.abc_flow import AbcFlow
    from taichi_sph2.metrics.errors import rel_l2
    from taichi_sph2.operators.reference import reference_operators
    from taichi_sph2.particles.lattice import lattice

    result, m = run_job(tmp_path, ["scene=abc_flow_kinematic", "debug=tiny"])
    x = lattice([8, 8, 8], 0.25, lower=[-1, -1, -1])
    abc = AbcFlow()
    dom = Domain(3, (-1.0,) * 3, (2.0,) * 3, (True,) * 3)
    ref = reference_operators(x, abc.velocity(x, 0.0)[:, 0], np.full(512, 0.25**3), 0.3, dom)
    row = m.iloc[0]
    assert np.isclose(row["err_grad_vx"], rel_l2(ref["g2"][:, :, 0], abc.grad_u(x, 0.0)), rtol=1e-8)
    assert np.isclose(row["err_lap_vx"], rel_l2(ref["lap"][:, 0], abc.laplacian_u(x, 0.0)), rtol=1e-8)
    assert np.isclose(row["ke"], row["ke_exact"], rtol=1e-12)  # exact field on a full period


@pytest.mark.slow
@pytest.mark.parametrize("scene,t_end", [("abc_flow_kinematic", 0.5), ("abc_flow", 0.1)])
def test_abc_flow_8000_particles_done_when(tmp_path, scene, t_end):
    """Issue #15's bar: 8000 particles in 3D to t_end, ok, finite rows, ERR lap u_x < 0.02 at
    t = 0 (observed 0.0092; err_grad_vx 0.018)."""
    from tolerances import ABC_LAP_T0_MAX

    result, m = run_job(tmp_path, [f"scene={scene}", f"scene.t_end={t_end}",
                                   "output.snapshots=false"])
    assert result["status"] == "ok", result["info"]
    assert result["info"]["n_particles"] == 8000
    assert np.isclose(m["t"].iloc[-1], t_end) and not _finite_numbers(m)
    assert m["err_lap_vx"].iloc[0] < ABC_LAP_T0_MAX
    for c in ("err_grad_vx", "err_lap_vx", "err_u", "cond_max"):
        assert c in m.columns


def _probe_step_class():
    from taichi_sph2.effects.base import Effect

    class ProbeStep(Effect):
        """A test effect: writes a record no list in the package knows."""
        name = "probe"
        reads = ("x",)

        def apply(self, state, ctx):
            ctx.records["probe_step_x10"] = 10 * ctx.step

    return ProbeStep


ProbeStep = _probe_step_class()


class _Probe:
    """A test effect: writes a record no list in the package knows; ``phase`` as given."""

    def __init__(self, phase="step"):
        from taichi_sph2.effects.base import Effect

        class Probe(Effect):
            name = "probe"
            reads = ("x",)

            def apply(self, state, ctx):
                ctx.records["probe_step_x10"] = 10 * ctx.step

        Probe.phase = phase
        self.cls = Probe


def test_every_record_an_effect_writes_reaches_metrics_csv(tmp_path):
    """A user's effect joins a scheme by config (``scheme.extra_effects``, a partial of its
    class, made fresh for the run); the record it writes becomes a metrics column."""
    target = f"{__name__}.ProbeStep"
    result, m = run_job(tmp_path, ["scene=taylor_green_kinematic", "debug=tiny",
                                   f"scheme.extra_effects={{probe: {{_target_: {target}, "
                                   "_partial_: true}}"])
    assert result["status"] == "ok"
    assert [p["name"] for p in result["info"]["pipeline"]][-1] == "probe"
    assert list(m["probe_step_x10"]) == [10 * s for s in m["step"]]


def test_an_extra_effect_must_be_an_effect():
    from taichi_sph2.config.build import build_spec

    with pytest.raises(ValueError, match=r"scheme\.extra_effects\.probe: dict is not an Effect"):
        build_spec(compose_cfg(["scene=taylor_green_kinematic", "scheme.extra_effects={probe: "
                                "{_target_: builtins.dict, _partial_: true}}"]))


def test_effects_run_by_phase_then_config_order():
    """A ``start``-phase effect listed last runs first; an unknown phase is rejected."""
    start = _Probe("start").cls()
    effects = [make_effect("layout"), make_effect("exact_operators"), start]
    assert [e.name for e in Pipeline(effects, provided=("x", "V")).effects] == \
        ["probe", "layout", "exact_operators"]
    bad = _Probe("later").cls()
    with pytest.raises(ValueError, match="phase 'later'"):
        Pipeline([bad], provided=("x",))


@pytest.mark.parametrize("overrides,match", [
    (["scene=abc_flow", "+scene.U=2"], r"scene\.U is not a scene option \(allowed: .*A, B, C"),
    (["+scene.n=12"], r"scene\.n is not a scene option"),  # a static_disorder key on Taylor-Green
    (["scene=static_disorder", "+scene.dx=0.1"], r"scene\.dx is not a scene option"),
    (["scene._target_=os.path.join"], r"scene\._target_='os\.path\.join' is not a taichi_sph2 "
                                      r"Scene class"),
    (["scene._target_=taichi_sph2.scenes.nowhere.Scene"],
     r"not an importable scene class.*one of .*AbcFlowScene"),
    (["scene=abc_flow", "scene.k=1.0"], r"scene\.k=1\.0 must be a multiple of pi"),
])
def test_each_scene_accepts_only_its_own_keys(overrides, match):
    """No union schema: a key of another scene is rejected, naming the allowed ones."""
    from taichi_sph2.config.build import build_spec

    with pytest.raises(ValueError, match=match):
        build_spec(compose_cfg(overrides))


def test_scene_class_declares_dimension_kinds_and_state():
    """The 3D scene's run state: dimension 3, a kind per particle (all fluid), dt from the
    run for the operator service, and a 3D regularizer."""
    from taichi_sph2.config.build import build_spec
    from taichi_sph2.scenes.base import KINDS
    from taichi_sph2.simulation.runner import build

    spec, _ = build_spec(compose_cfg(["scene=abc_flow", "debug=tiny", "regularizer=fixed"]))
    assert spec.scene_class.dim == 3 and spec.scene == "abc_flow"
    sc, state, pipeline, ctx = build(spec)
    assert state.dim == 3 and state["x"].shape == (512, 3) and ctx.ops.dim == 3
    assert state["kind"].dtype == np.int8 and np.all(state["kind"] == KINDS["fluid"])
    perm = np.random.default_rng(0).permutation(512)
    state["kind"][:5] = KINDS["wall"]
    ctx.permute(perm)
    assert np.array_equal(np.sort(np.flatnonzero(state["kind"] == KINDS["wall"])),
                          np.sort(np.flatnonzero(np.isin(perm, np.arange(5)))))


def test_the_run_step_reaches_the_kalman_policy():
    """``dt`` goes from the run to the operator service (no injection by the run loop): with
    time.dt = 2.5e-4 the Kalman Q = q dt uses that step, not the option's default 1e-3."""
    from taichi_sph2.config.build import build_spec
    from taichi_sph2.simulation.runner import build

    spec, _ = build_spec(compose_cfg(["scene=taylor_green_kinematic", "debug=tiny",
                                      "regularizer=kalman", "time.dt=2.5e-4"]))
    assert spec.regularizer.keywords.get("dt") is None  # the config leaves it to the run
    _, _, _, ctx = build(spec)
    assert ctx.dt == 2.5e-4 and ctx.ops.reg.dt == 2.5e-4


@pytest.mark.parametrize("scene", ["taylor_green", "dam_break", "static_disorder"])
def test_perturb_jitters_the_fluid_only_seeded_and_within_its_bound(scene):
    """``scene.perturb`` (PySPH's ``--perturb``, a fraction of dx): each fluid particle moves
    by at most perturb dx / 2 along each axis (wrapped on a periodic box), the walls stay on
    their lattice, the same seed gives the same layout, another seed another one, and
    perturb = 0 leaves the scene's own layout bit for bit."""
    from taichi_sph2.config.build import _scene_class, _scene_values
    from taichi_sph2.scenes.base import KINDS, build_scene

    def layout(*extra, own=False):   # own: the scene's setup alone, without build_scene
        cfg = compose_cfg([f"scene={scene}", "debug=tiny", "scene.perturb=0", *extra])
        cls = _scene_class(cfg)
        params = _scene_values(cfg, cls)
        if own:
            return cls.setup(params, support=2.4) if cls.uses_support else cls.setup(params)
        return build_scene(cls, params, support=2.4)

    ref, a = layout(own=True), layout("scene.perturb=0.2")
    fluid = ref.kind == KINDS["fluid"]
    d = ref.domain.min_image_np(a.x - ref.x)
    assert np.all(np.abs(d[fluid]) <= 0.1 * ref.dx + 1e-15)
    assert np.abs(d[fluid]).max() > 0.09 * ref.dx   # it does move them (uniform on +-0.1 dx)
    np.testing.assert_array_equal(a.x[~fluid], ref.x[~fluid])
    np.testing.assert_array_equal(layout("scene.perturb=0.2").x, a.x)
    assert not np.array_equal(layout("scene.perturb=0.2", "scene.perturb_seed=1").x, a.x)
    np.testing.assert_array_equal(layout("scene.perturb=0").x, ref.x)
    assert np.all(ref.domain.wrap(a.x) == a.x)   # inside the box
