"""Free surfaces (docs/free_surface.md): the detection against geometry, the pressure solve with
p = 0 on the surface, gravity and the hydrostatic wall rows in a tank at rest, the two scenes,
and that a scene without a free surface has none of it."""

import numpy as np
import pytest

from helpers import compose_cfg, run_job
from tolerances import FS_DETECT_NORMAL_DOT, FS_HYDROSTATIC_P_REL, FS_TANK_U_REL


def _layout(x, V, dom, dx, h_over_dx=1.2):
    from taichi_sph2 import runtime
    from taichi_sph2.operators.service import Operators

    runtime.ensure_initialized()
    ops = Operators(2, "wendland_c2", "none", {}, h_over_dx * dx, dx, dom)
    return ops.update(x, V)


def test_lattice_lambda_is_the_interior_particles_own():
    """``a_0`` (a NumPy sum over the full lattice) equals lambda_min(A_i) of a particle deep
    inside a lattice disk, computed from the Taichi layout's L_i = A_i^-1."""
    from taichi_sph2.effects.free_surface import detect, lattice_lambda
    from taichi_sph2.kernels import KERNELS
    from taichi_sph2.particles.domain import Domain
    from taichi_sph2.scenes.elliptical_drop import lattice_disk

    dx = 0.05
    x = lattice_disk(1.0, dx)
    lay = _layout(x, np.full(len(x), dx * dx), Domain(2, (-1, -1), (2, 2), (False, False)), dx)
    a0 = lattice_lambda(KERNELS["wendland_c2"](2, 1.2), 1.2 * dx, dx, 2)
    _, _, lam = detect(lay, np.zeros(len(x), dtype=np.int8), a0)
    deep = np.linalg.norm(x, axis=1) < 1.0 - 3 * dx
    assert np.allclose(lam[deep], 1.0, rtol=0, atol=1e-10)


def test_flat_surface_is_exactly_the_top_and_bottom_rows():
    """A strip periodic in x, open in y: the top and the bottom rows are the surface and no
    other particle; their normals are (0, 1) and (0, -1) (the strip's symmetry)."""
    from taichi_sph2.effects.free_surface import detect, lattice_lambda
    from taichi_sph2.kernels import KERNELS
    from taichi_sph2.particles.domain import Domain
    from taichi_sph2.particles.lattice import lattice

    dx = 0.1
    x = lattice([20, 8], dx)
    lay = _layout(x, np.full(len(x), dx * dx), Domain(2, (0, 0), (2.0, 0.8), (True, False)), dx)
    a0 = lattice_lambda(KERNELS["wendland_c2"](2, 1.2), 1.2 * dx, dx, 2)
    surface, normal, _ = detect(lay, np.zeros(len(x), dtype=np.int8), a0)
    top, bottom = x[:, 1] > 0.8 - dx, x[:, 1] < dx
    assert np.array_equal(surface, top | bottom)
    assert np.allclose(normal[top], [0.0, 1.0], atol=1e-12)
    assert np.allclose(normal[bottom], [0.0, -1.0], atol=1e-12)


def test_disk_surface_is_its_rim_with_radial_normals():
    """The lattice disk: every particle within half a spacing of the circle is surface, none
    deeper than two spacings; the normals of the surface particles point outwards
    (n . x / |x| above the tolerance for each)."""
    from taichi_sph2.effects.free_surface import detect, lattice_lambda
    from taichi_sph2.kernels import KERNELS
    from taichi_sph2.particles.domain import Domain
    from taichi_sph2.scenes.elliptical_drop import lattice_disk

    dx = 0.05
    x = lattice_disk(1.0, dx)
    lay = _layout(x, np.full(len(x), dx * dx), Domain(2, (-1, -1), (2, 2), (False, False)), dx)
    a0 = lattice_lambda(KERNELS["wendland_c2"](2, 1.2), 1.2 * dx, dx, 2)
    surface, normal, _ = detect(lay, np.zeros(len(x), dtype=np.int8), a0)
    r = np.linalg.norm(x, axis=1)
    assert surface[r > 1.0 - 0.5 * dx].all()
    assert not surface[r < 1.0 - 2 * dx].any()
    radial = np.einsum("ia,ia->i", normal[surface], x[surface] / r[surface, None])
    assert radial.min() > FS_DETECT_NORMAL_DOT


def test_a_stretched_interior_is_not_surface():
    """The drop's late layout: the lattice stretched 3.8 : 1 (y : x, area kept, the exact
    flow's at t = 0.0076 s). Its interior particles' lambda falls below Marrone's 0.2 (the
    support holds few particles along y), but the scan region finds the fluid above each:
    only the rim is surface."""
    from taichi_sph2.analytic.elliptical_drop import EllipticalDrop
    from taichi_sph2.effects.free_surface import detect, lattice_lambda
    from taichi_sph2.kernels import KERNELS
    from taichi_sph2.particles.domain import Domain
    from taichi_sph2.scenes.elliptical_drop import lattice_disk

    dx = 0.05
    a, b = EllipticalDrop().semi_axes(0.0076)
    x0 = lattice_disk(1.0, dx)
    x = x0 * [a, b]
    lay = _layout(x, np.full(len(x), dx * dx), Domain(2, (-1, -2), (2, 4), (False, False)), dx)
    a0 = lattice_lambda(KERNELS["wendland_c2"](2, 1.2), 1.2 * dx, dx, 2)
    surface, _, lam = detect(lay, np.zeros(len(x), dtype=np.int8), a0)
    r0 = np.linalg.norm(x0, axis=1)
    assert (lam[r0 < 0.5] < 0.2).all()             # Marrone's shortcut would flag them all
    assert not surface[r0 < 1.0 - 3 * dx].any()
    assert surface[r0 > 1.0 - 0.5 * dx].all()


def test_scenes_without_a_free_surface_have_none_of_it():
    """Taylor-Green: no free_surface or gravity effect, no surface or normal array; the drop:
    the detection but no gravity; the dam break: both, detection before the projection."""
    from taichi_sph2.config.build import build_spec
    from taichi_sph2.simulation.runner import _setup

    def names(overrides):
        spec, _ = build_spec(compose_cfg(overrides))
        effects = spec.scheme.pipeline(_setup(spec))
        return [e.name for e in effects], {f for e in effects for f in e.writes}

    tg, tg_fields = names([])
    assert not {"free_surface", "gravity"} & set(tg) and not {"surface", "normal"} & tg_fields
    drop, _ = names(["scene=elliptical_drop"])
    assert "free_surface" in drop and "gravity" not in drop
    dam, _ = names(["scene=dam_break", "debug=tiny"])
    assert dam.index("free_surface") < dam.index("gravity") < dam.index("pressure_projection")


@pytest.mark.parametrize("overrides,key", [(["scheme=accurate"], "projection"),
                                           (["scheme=paper", "scheme/projection=exact"],
                                            "projection"),
                                           (["scheme=shifted"], "shifting")])
def test_parts_without_a_free_surface_are_refused_before_work(overrides, key):
    """The orthogonal and the exact projection (a periodic box's null space) and the PS-A
    shifting (no surface-aware form) refuse a free-surface scene, naming the key."""
    from taichi_sph2.config.build import build_spec

    with pytest.raises(ValueError, match=f"scheme/{key}=.*not available with a free surface"):
        build_spec(compose_cfg(["scene=elliptical_drop", *overrides]))


@pytest.mark.slow   # default tier under 3 min on the 2-core machine (tiering of 2026-12-22)
@pytest.mark.parametrize("scene,columns", [
    ("elliptical_drop", {"semi_major", "semi_minor", "err_semi_major", "n_surface"}),
    ("dam_break", {"T", "front", "front_exp", "n_surface"})])
def test_tiny_free_surface_runs_are_ok_with_their_columns(tmp_path, scene, columns):
    res, m = run_job(tmp_path / "run", ["debug=tiny", f"scene={scene}"])
    assert res["status"] == "ok", res.get("reason")
    assert columns <= set(m.columns)
    assert (m.n_surface > 0).all() and m.ppe_converged.all()


@pytest.mark.slow
def test_the_elliptical_drop_follows_monaghans_exact_semi_major_axis(tmp_path):
    """``python -m taichi_sph2 scene=elliptical_drop`` (about 30 s): ends ok at t = 0.0076 s
    with metrics.csv's ``semi_major``, its last row within issue #31's 1 % of the exact
    ellipse (the ODE of taichi_sph2.analytic.elliptical_drop, its own tests there); measured
    +0.25 % (docs/results.md)."""
    from tolerances import FS_DROP_SEMI_MAJOR_REL

    from taichi_sph2.analytic.elliptical_drop import EllipticalDrop

    res, m = run_job(tmp_path / "run", ["scene=elliptical_drop", "output.snapshots=false"])
    assert res["status"] == "ok", res.get("info", {}).get("reason")
    t, b = float(m["t"].iloc[-1]), float(m["semi_major"].iloc[-1])
    assert t == pytest.approx(0.0076)
    exact = float(EllipticalDrop().semi_major(t))
    assert abs(b / exact - 1.0) < FS_DROP_SEMI_MAJOR_REL
    assert float(m["err_semi_major"].iloc[-1]) == pytest.approx(abs(b / exact - 1.0), rel=1e-6)


@pytest.mark.slow
def test_water_at_rest_in_a_tank_stays_at_rest_with_the_hydrostatic_pressure(tmp_path):
    """The dam break with a tank as wide as the column (nothing to collapse): after 0.3 s the
    fluid's speed stays below a small fraction of sqrt(g H) and the pressure of the fluid
    below the surface layers is rho g (H - y) (the wall rows' hydrostatic part, the Dirichlet
    surface, gravity)."""
    out = tmp_path / "run"
    res, m = run_job(out, ["scene=dam_break", "scene.tank=1", "scene.dx=0.05",
                           "scene.t_end=0.3", "output.output_times=[0.3]"])
    assert res["status"] == "ok", res.get("reason")
    with np.load(out / "snapshots" / "t_0.3000.npz") as z:
        kind, u, p, x = (z[k] for k in ("kind", "u", "p", "x"))
    fluid = kind == 0
    g, H, rho = 9.81, 2.0, 1000.0
    assert np.linalg.norm(u[fluid], axis=1).max() < FS_TANK_U_REL * np.sqrt(g * H)
    deep = fluid & (x[:, 1] < H - 0.3)
    exact = rho * g * (H - x[deep, 1])
    assert np.abs(p[deep] - exact).max() < FS_HYDROSTATIC_P_REL * rho * g * H


def test_surface_aware_shift_keeps_only_the_tangential_part_near_the_surface():
    """ps_a_ops (Khayyer et al. 2017): on the strip, a shift of the top two rows (the surface
    and its neighbours within the support) loses its normal (y) part, the bulk keeps all of
    it; the plain PS-A is refused with a free surface, its surface-aware form is not."""
    from taichi_sph2.effects.free_surface import detect, lattice_lambda
    from taichi_sph2.effects.shifting import Shifting, surface_aware
    from taichi_sph2.kernels import KERNELS
    from taichi_sph2.particles.domain import Domain
    from taichi_sph2.particles.lattice import lattice

    dx = 0.1
    x = lattice([20, 12], dx)
    lay = _layout(x, np.full(len(x), dx * dx), Domain(2, (0, 0), (2.0, 1.2), (True, False)), dx)
    a0 = lattice_lambda(KERNELS["wendland_c2"](2, 1.2), 1.2 * dx, dx, 2)
    surface, normal, _ = detect(lay, np.zeros(len(x), dtype=np.int8), a0)
    dr = np.random.default_rng(1).normal(size=x.shape)
    out = surface_aware(dr, lay, surface, normal)
    depth = np.minimum(1.2 - x[:, 1], x[:, 1])           # distance from the nearer open side
    near = depth < 0.5 * dx + 2.4 * dx                    # a surface row within the support 2h
    assert np.allclose(out[near, 1], 0.0, atol=1e-12) and np.allclose(out[:, 0], dr[:, 0])
    assert np.array_equal(out[~near], dr[~near]) and (~near).any()
    assert not Shifting().supports_free_surface and Shifting(free_surface="ops").supports_free_surface


def test_clipped_pressure_is_the_plain_solve_without_its_tension():
    """scheme.projection.clip_pressure (MPS practice, Koshizuka & Oka 1996): on the strip with
    p = 0 on its top and bottom rows and a u* whose divergence changes sign, the plain
    Dirichlet solve has negative pressures; the clipped one is max(p, 0) of it."""
    from taichi_sph2.effects.base import ParticleState, StepContext
    from taichi_sph2.effects.free_surface import detect, lattice_lambda
    from taichi_sph2.effects.pressure_projection import PressureProjection
    from taichi_sph2.kernels import KERNELS
    from taichi_sph2.operators.service import Operators
    from taichi_sph2.particles.domain import Domain
    from taichi_sph2.particles.lattice import lattice

    dx = 0.1
    x = lattice([20, 10], dx)
    V = np.full(len(x), dx * dx)
    dom = Domain(2, (0, 0), (2.0, 1.0), (True, False))
    ops = Operators(2, "wendland_c2", "none", {}, 1.2 * dx, dx, dom)
    lay = ops.update(x, V)
    a0 = lattice_lambda(KERNELS["wendland_c2"](2, 1.2), 1.2 * dx, dx, 2)
    surface, normal, _ = detect(lay, np.zeros(len(x), dtype=np.int8), a0)
    got = {}
    for clip in (False, True):
        st = ParticleState(len(x), 2)
        st["V"] = V
        st["u_star"] = np.stack([np.sin(np.pi * x[:, 0]), np.zeros(len(x))], 1)
        for name in ("p", "div_u_star", "surface"):
            st.allocate(name)
        st["surface"][:] = surface
        ctx = StepContext(dt=1e-3, ops=ops)
        PressureProjection(rho=1.0, rtol=1e-12, atol=0.0, maxiter=3000, warm_start="none",
                           laplacian="classical", divergence="sph1",
                           clip_pressure=clip).apply(st, ctx)
        assert ctx.records["ppe_converged"]
        got[clip] = st["p"].copy()
    assert (got[False] < -1.0).any() and (got[False] > 1.0).any()
    assert np.array_equal(got[True], np.maximum(got[False], 0.0))


def test_clip_pressure_without_a_free_surface_is_refused():
    """The clipping acts on the Dirichlet solve only: on a scene without a free surface the
    key would do nothing, so it is refused before any work, naming the key."""
    from taichi_sph2.config.build import build_spec

    with pytest.raises(ValueError, match="scheme=paper: scheme.projection.clip_pressure=true acts only on a free"):
        build_spec(compose_cfg(["scheme=paper", "scheme.projection.clip_pressure=true"]))
    build_spec(compose_cfg(["scene=dam_break", "scheme.projection.clip_pressure=true"]))
