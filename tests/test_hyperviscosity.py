"""The hyperviscosity effect (docs/isph.md §3.1): ``(V + c (L^q)^T V L^q) u** = V u*`` with ``L``
the SPH(2) Laplacian, ``q = 1`` (order 4) or 2 (order 8). Oracles: the V-adjoint symmetry and
the energy inequality of the symmetric form on a disordered layout, exactness for linear fields
(order 4) and quadratics (order 8; ``L`` is exact for quadratics), the analytic decay factor
``1 / (1 + c k^(4q))`` of a Fourier mode on the lattice, scale selectivity, and a run."""

import numpy as np
import pytest

from helpers import run_job
from test_projection import _jittered_ops
from tolerances import (EXACT_REL, HV_EQUAL_NOISE_KEPT_ABS, HV_LATTICE_RATE_REL, HV_RETRY_REL,
                        HV_MODE_KEPT_MIN, HV_NOISE_KEPT_MAX, HV_ORDER8_MODE_LOSS_RATIO_MAX, HV_SECOND_ORDER_NOISE_KEPT_MIN,
                        HV_SELF_ADJOINT_REL, HV_MATRIX_FREE_REL)

from taichi_sph2.effects.hyperviscosity import Hyperviscosity, smooth


def _laplacian(ops):
    return Hyperviscosity().laplacian(ops.stencils)


def _open_jittered_ops(n=14, seed=2):
    """A disordered layout in an open domain (fields need not be periodic)."""
    from taichi_sph2.operators.service import Operators
    from taichi_sph2.particles.domain import Domain

    rng = np.random.default_rng(seed)
    g = (np.arange(n) + 0.5) / n
    x = np.stack(np.meshgrid(g, g, indexing="ij"), -1).reshape(-1, 2)
    x = x + rng.uniform(-0.3, 0.3, x.shape) / n
    ops = Operators(2, "wendland_c2", "none", {}, 1.5 / n, 1 / n, Domain.from_box(2, None))
    V = np.full(len(x), 1 / n**2)
    ops.update(x, V)
    return ops, V, x


def _vdot(V, a, b):
    return float(np.sum(V[:, None] * a * b))


def test_smoothing_is_v_self_adjoint_and_never_adds_energy():
    """On a jittered layout: <S u, w>_V = <u, S w>_V and ||S u||_V <= ||u||_V for random
    fields; rows outside ``fluid`` (walls) are kept as they were."""
    ops, V = _jittered_ops(n=16, jitter=0.3)
    L = _laplacian(ops)
    rng = np.random.default_rng(7)
    u, w = rng.standard_normal((2, len(V), 2))
    c = 1.0 / np.abs(L.diagonal()).mean() ** 2   # c L^T V L ~ V: a strong, well-posed smoothing
    Su, its, ok = smooth(L, V, u, c)
    Sw, _, _ = smooth(L, V, w, c)
    assert ok and its > 1
    scale = (_vdot(V, u, u) * _vdot(V, w, w)) ** 0.5
    assert abs(_vdot(V, Su, w) - _vdot(V, u, Sw)) <= HV_SELF_ADJOINT_REL * scale
    assert _vdot(V, Su, Su) < _vdot(V, u, u)
    wall = np.zeros(len(V), dtype=bool)
    wall[:20] = True
    Sm, _, ok = smooth(L, V, u, c, fluid=~wall)
    assert ok and np.array_equal(Sm[wall], u[wall]) and not np.allclose(Sm[~wall], u[~wall])


def test_linear_fields_pass_unchanged_on_a_disordered_layout():
    """The SPH(2) Laplacian of a linear field is zero on any layout, so the smoothing keeps it
    (open domain: the field need not be periodic)."""
    ops, V, x = _open_jittered_ops()
    L = _laplacian(ops)
    u = np.stack([0.3 + 2.0 * x[:, 0] - x[:, 1], -1.0 + 0.5 * x[:, 0] + 4.0 * x[:, 1]], 1)
    Su, _, ok = smooth(L, V, u, 1.0 / np.abs(L.diagonal()).mean() ** 2)
    assert ok
    # L u is round-off (measured 2e-11), so CG from u* stops at once: exact to EXACT_REL
    assert np.abs(Su - u).max() <= EXACT_REL * np.abs(u).max()


def test_order_8_keeps_quadratics_and_order_4_does_not():
    """``L`` maps a quadratic to a constant on any layout and a constant to zero, so the
    order-8 operator ``L L`` annihilates quadratics: the smoothing keeps them to round-off. The
    order-4 one with the same strength moves them (measured 1e-3 of their size)."""
    ops, V, x = _open_jittered_ops()
    u = np.stack([0.3 + 2.0 * x[:, 0] ** 2 - x[:, 0] * x[:, 1],
                  -1.0 + 0.5 * x[:, 1] ** 2 + 4.0 * x[:, 0]], 1)
    L4 = Hyperviscosity(nu4=1.0).operator(ops.stencils)
    L8 = Hyperviscosity(nu8=1.0).operator(ops.stencils)
    assert Hyperviscosity(nu8=1.0).order == 8 and Hyperviscosity().order == 4
    S8, _, ok8 = smooth(L8, V, u, 1.0 / np.abs(L8.diagonal()).mean() ** 2)
    S4, _, ok4 = smooth(L4, V, u, 1.0 / np.abs(L4.diagonal()).mean() ** 2)
    assert ok8 and ok4
    assert np.abs(S8 - u).max() <= EXACT_REL * np.abs(u).max()
    assert np.abs(S4 - u).max() > 1e3 * EXACT_REL * np.abs(u).max()


def test_the_coefficient_names_its_order():
    """``nu4`` or ``nu8``, not both; each must be positive, and the message names the key."""
    with pytest.raises(ValueError, match="not both"):
        Hyperviscosity(nu4=1e-5, nu8=1e-10)
    with pytest.raises(ValueError, match=r"^nu8=0\.0 must be > 0 \[m\^8/s\]"):
        Hyperviscosity(nu8=0.0)
    with pytest.raises(ValueError, match=r"^nu4=-1\.0 must be > 0 \[m\^4/s\]"):
        Hyperviscosity(nu4=-1.0)


@pytest.mark.parametrize("power", [1, 2])
def test_lattice_mode_decays_at_nu_k_to_the_order(power):
    """On the periodic lattice ``(L^q)^T V L^q = V grad^(4q)`` to the Laplacian's truncation
    error: the mode sin(2 pi x) keeps 1 / (1 + c k^(4q)) of itself (order 4 and order 8)."""
    ops, V = _jittered_ops(n=32, jitter=0.0)
    L = Hyperviscosity(**({"nu4": 1.0} if power == 1 else {"nu8": 1.0})).operator(ops.stencils)
    k = 2 * np.pi
    u = np.sin(k * ops.x[:, 0])[:, None]
    c = 0.5 / k ** (4 * power)
    Su, _, ok = smooth(L, V, u, c)
    kept = float(Su[:, 0] @ u[:, 0] / (u[:, 0] @ u[:, 0]))
    rate = (1.0 / kept - 1.0) / (c * k ** (4 * power))
    assert ok and abs(rate - 1.0) <= HV_LATTICE_RATE_REL


def test_particle_noise_is_damped_and_the_flow_kept():
    """Scale selectivity on a jittered layout: with c |k|^4 = 1e-3 for the smooth mode
    (k = 2 pi), random particle noise loses half of its V-norm while the mode keeps nearly all
    of it; a second-order smoothing that damps the mode as much leaves the noise nearly whole."""
    import scipy.sparse as sp
    import scipy.sparse.linalg as spla

    ops, V = _jittered_ops(n=32, jitter=0.3)
    L = _laplacian(ops)
    k = 2 * np.pi
    x = ops.x
    mode = np.stack([np.sin(k * x[:, 0]) * np.cos(k * x[:, 1]),
                     -np.cos(k * x[:, 0]) * np.sin(k * x[:, 1])], 1)
    noise = np.random.default_rng(4).standard_normal(mode.shape)
    c = 1e-3 / (2 * k**2) ** 2   # |k|^2 = 2 k^2 for the 2D mode

    def kept(u):
        Su, _, ok = smooth(L, V, u, c)
        assert ok
        return (_vdot(V, Su, Su) / _vdot(V, u, u)) ** 0.5

    assert kept(mode) >= HV_MODE_KEPT_MIN
    assert kept(noise) <= HV_NOISE_KEPT_MAX
    A = (sp.identity(len(V)) - 1e-3 / (2 * k**2) * L).tocsc()   # (I - c2 L), c2 |k|^2 = 1e-3
    second = np.stack([spla.spsolve(A, noise[:, a]) for a in range(2)], 1)
    kept2 = (_vdot(V, second, second) / _vdot(V, noise, noise)) ** 0.5
    assert kept2 >= HV_SECOND_ORDER_NOISE_KEPT_MIN


def test_order_8_damps_the_noise_as_much_and_spares_the_flow():
    """At c8 |k|^8 = 1e-6 the order-8 smoothing damps random particle noise on the jittered
    layout as much as the order-4 one at c4 |k|^4 = 1e-3 (measured 0.503 of its norm kept by
    both), while the smooth mode loses 1e-6 of its norm instead of 1e-3: the flow pays ~1000x
    less for the same damping of the noise."""
    ops, V = _jittered_ops(n=32, jitter=0.3)
    k = 2 * np.pi
    x = ops.x
    mode = np.stack([np.sin(k * x[:, 0]) * np.cos(k * x[:, 1]),
                     -np.cos(k * x[:, 0]) * np.sin(k * x[:, 1])], 1)
    noise = np.random.default_rng(4).standard_normal(mode.shape)

    def kept(hv, c, u):
        Su, _, ok = smooth(hv.operator(ops.stencils), V, u, c)
        assert ok
        return (_vdot(V, Su, Su) / _vdot(V, u, u)) ** 0.5

    k2 = 2 * k**2   # |k|^2 of the 2D mode
    h4, h8 = Hyperviscosity(nu4=1.0), Hyperviscosity(nu8=1.0)
    c4, c8 = 1e-3 / k2**2, 1e-6 / k2**4
    noise8, noise4 = kept(h8, c8, noise), kept(h4, c4, noise)
    assert noise8 <= HV_NOISE_KEPT_MAX and abs(noise8 - noise4) <= HV_EQUAL_NOISE_KEPT_ABS
    loss4, loss8 = 1.0 - kept(h4, c4, mode), 1.0 - kept(h8, c8, mode)
    assert loss8 <= HV_ORDER8_MODE_LOSS_RATIO_MAX * loss4


@pytest.mark.slow
@pytest.mark.parametrize("option", ["sph2", "sph2_8"])
def test_hyperviscosity_run_is_ok_and_dissipative(tmp_path, option):
    """The tiny Taylor-Green run with hyperviscosity (order 4 or 8), the deformation support and
    the orthogonal projection ends ok; every solve converged, no step of the smoothing added
    energy and the kinetic energy never rose between metrics rows."""
    import json

    import pandas as pd

    out = tmp_path / "run"
    res, _ = run_job(out, ["debug=tiny", f"scheme/hyperviscosity={option}", "scheme/support=deformation",
                           "scheme/projection=orthogonal"])
    assert res["status"] == "ok"
    names = [e["name"] for e in json.loads((out / "pipeline.json").read_text())["pipeline"]]
    assert names[names.index("viscosity") + 1] == "hyperviscosity"
    m = pd.read_csv(out / "metrics.csv")
    assert m.hv_converged.all() and (m.hv_energy_ratio <= 1.0).all()
    assert (np.diff(m.ke) <= 1e-12).all()


@pytest.mark.slow
@pytest.mark.parametrize("option", ["sph2", "sph2_8"])
@pytest.mark.parametrize("scene", ["cavity", "abc_flow"])
def test_hyperviscosity_runs_with_walls_and_in_3d(tmp_path, scene, option):
    """The same effect on the wall scene and in 3D: ok, every solve converged. In 3D (periodic)
    no step added energy; with walls the kept wall velocities (the moving lid) enter the fluid
    rows, so the smoothing may pass the lid's energy on, as viscosity does."""
    import pandas as pd

    res, _ = run_job(tmp_path / "run", ["debug=tiny", f"scene={scene}", f"scheme/hyperviscosity={option}"])
    assert res["status"] == "ok"
    m = pd.read_csv(tmp_path / "run" / "metrics.csv")
    assert m.hv_converged.all()
    if scene == "abc_flow":
        assert (m.hv_energy_ratio <= 1.0).all()


@pytest.mark.parametrize("clip,sets", [(False, 1), (True, 2)])
def test_the_ppe_and_the_smoothing_share_one_laplacian_per_layout(tmp_path, clip, sets):
    """With the approximate projection and the smoothing both on, a step computes the SPH(2)
    Laplacian's coefficients once (one ``LayoutStencils`` per layout, shared by the effects),
    not twice; each new layout computes them again. A PPE with other options
    (``clip_negative``) gets its own set beside the smoothing's: two per layout, each effect
    its own."""
    from unittest import mock

    from taichi_sph2.operators import stencils as st
    from taichi_sph2.operators.service import Operators

    matrices, layouts = [], []
    real_init, real_update = st.LayoutStencils.__init__, Operators.update

    def init(self, *a):
        matrices.append(self)
        real_init(self, *a)

    def update(self, *a, **k):
        layouts.append(1)
        return real_update(self, *a, **k)

    with mock.patch.object(st.LayoutStencils, "__init__", init), \
         mock.patch.object(Operators, "update", update):
        res, m = run_job(tmp_path / "run", [
            "debug=tiny", "scheme/hyperviscosity=sph2", "scene.t_end=0.01", "scheme/support=fixed",
            "scheme/projection=approximate",
            f"scheme.projection.clip_negative={clip}"])
    assert res["status"] == "ok" and m.hv_converged.all() and m.ppe_converged.all()
    assert len(layouts) >= 2 and len(matrices) == len(layouts)   # one per layout
    assert all(s.n_computed == sets for s in matrices)
    a_ppe, _ = matrices[-1].laplacian(clip_negative=clip)
    a_hv, _ = matrices[-1].laplacian()
    assert (a_ppe is not a_hv) == clip   # a set of its own only for other options
    assert (a_ppe >= 0).all() or not clip


@pytest.mark.parametrize("option", [{"nu4": 1.0}, {"nu8": 1.0}], ids=["order4", "order8"])
@pytest.mark.parametrize("preconditioner", ["factor", "jacobi"])
def test_the_matrix_free_solve_equals_the_assembled_reference(option, preconditioner):
    """The effect's solve (the stencil's fused product, every component at once, the nested
    factor or the Jacobi preconditioner) gives the assembled Jacobi-CG's smoothing (``smooth``)
    to the solver's tolerance, with rows kept as walls; those rows are untouched."""
    ops, V = _jittered_ops(n=16, jitter=0.3)
    u = np.random.default_rng(1).standard_normal((len(V), 2))
    hv = Hyperviscosity(**option, preconditioner=preconditioner, rtol=1e-13)
    Lq = hv.operator(ops.stencils)
    c = (0.3 if "nu8" in option else 1.0) / np.abs(Lq.diagonal()).mean() ** 2
    fluid = np.ones(len(V), dtype=bool)
    fluid[:20] = False
    ref, _, ok_ref = smooth(Lq, V, u, c, fluid=fluid, rtol=1e-14, maxiter=20000)
    got, its, ok = hv.solve(ops.stencils.laplacian_stencil(), V, u, c, fluid)
    assert ok and ok_ref and its >= 1
    assert np.abs(got - ref).max() <= HV_MATRIX_FREE_REL * np.abs(ref).max()
    assert np.array_equal(got[~fluid], u[~fluid])


def test_a_solve_that_does_not_converge_is_a_numerical_breakdown():
    """A smoothing whose CG stops at ``maxiter`` ends the run ``diverged`` (a
    NumericalBreakdown naming the solve), instead of going on at maxiter iterations a step;
    the same layout with the default ``maxiter`` converges and records it."""
    from types import SimpleNamespace

    from taichi_sph2.flags import NumericalBreakdown

    ops, V = _jittered_ops(n=16, jitter=0.3)
    u = np.random.default_rng(3).standard_normal((len(V), 2))

    def apply(**options):
        state = {"u_star": u.copy(), "V": V, "kind": np.zeros(len(V), dtype=np.int8)}
        ctx = SimpleNamespace(dt=1.0, stencils=ops.stencils, records={})
        Hyperviscosity(nu8=1e-9, preconditioner="jacobi", **options).apply(state, ctx)
        return ctx.records

    with pytest.raises(NumericalBreakdown, match="did not reach rtol=1e-08 in 2 iterations"):
        apply(maxiter=2)
    rec = apply()
    assert rec["hv_converged"] and 2 < rec["hv_iterations"] < 2000


def test_a_solve_that_stalls_on_a_stale_factor_is_retried_with_a_fresh_one():
    """A CG that does not converge with the factor of another layout is solved again, once,
    with a fresh f64 factor of this step's matrix (hv_iterations counts both), and does not
    end the run; the answer is the assembled reference's (``smooth``, SciPy's CG on the explicit
    ``V + c L^T V L``) to the tolerance."""
    from types import SimpleNamespace

    ops_a, V = _jittered_ops(n=16, jitter=0.3, seed=0)
    ops_b, _ = _jittered_ops(n=16, jitter=0.3, seed=5)
    u = np.random.default_rng(3).standard_normal((len(V), 2))
    kind = np.zeros(len(V), dtype=np.int8)
    hv = Hyperviscosity(nu4=1e-4, maxiter=1, refactor_iterations=100, refactor_every=100)
    for ops in (ops_a, ops_b):      # the factor of layout a, then layout b's solve with it
        state = {"u_star": u.copy(), "V": V, "kind": kind}
        ctx = SimpleNamespace(dt=1.0, stencils=ops.stencils, records={})
        hv.apply(state, ctx)
    assert ctx.records["hv_converged"] and ctx.records["hv_iterations"] == 2
    assert ctx.records["hv_refactored"] == 1
    L = Hyperviscosity.laplacian(ops_b.stencils)
    want, _, ok = smooth(L, V, u, 1e-4, rtol=1e-12)
    assert ok and np.abs(state["u_star"] - want).max() <= HV_RETRY_REL * np.abs(u).max()
