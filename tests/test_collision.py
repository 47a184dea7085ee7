"""The guards of scheme=free_surface_impact (docs/free_surface.md §4.2): the particle collision
model (Kruisbrink et al. 2018) against the collision of two bodies worked by hand, the
number-density criterion of the detection against a brute-force kernel sum, and the dam
break's main-body front against a hand-built layout."""

from types import SimpleNamespace

import numpy as np
import pytest

from test_free_surface import _layout


def _lattice(n, dx):
    from taichi_sph2.particles.domain import Domain
    from taichi_sph2.particles.lattice import lattice

    x = lattice([n, n], dx)
    return x, Domain(2, (-10 * dx, -10 * dx), ((n + 10) * dx, (n + 10) * dx), (False, False))


def _collide(x, u, kind, dom, dx, **opts):
    from taichi_sph2.effects.collision import Collision

    V = np.full(len(x), dx * dx)
    state = {"kind": kind, "V": V, "u": u.copy(), "u_wall": np.zeros_like(u)}
    ctx = SimpleNamespace(layout=_layout(x, V, dom, dx), records={})
    Collision(**opts).apply(state, ctx)
    return state["u"], ctx.records["collisions"]


def test_a_lattice_never_collides():
    """Every pair of a lattice is at least dx apart, above the collision distance: random
    velocities are left as they are."""
    dx = 0.1
    x, dom = _lattice(8, dx)
    u = np.random.default_rng(3).normal(size=x.shape)
    out, n = _collide(x, u, np.zeros(len(x), dtype=np.int8), dom, dx, distance=0.9)
    assert n == 0 and np.array_equal(out, u)


@pytest.mark.parametrize("e", [0.0, 0.5, 1.0])
def test_two_approaching_particles_collide_like_two_bodies(e):
    """Particle a moved to 0.6 dx of its right neighbour b, the two approaching along the line
    of centres with a tangential velocity on top: after the collision the normal relative
    velocity is -e times what it was, the tangential one and the pair's momentum are
    unchanged, every other particle keeps its velocity (two equal bodies, by hand)."""
    dx = 0.1
    x, dom = _lattice(6, dx)
    a = int(np.flatnonzero((np.abs(x[:, 0] - 2.5 * dx) < 1e-9) & (np.abs(x[:, 1] - 2.5 * dx) < 1e-9))[0])
    b = int(np.flatnonzero((np.abs(x[:, 0] - 3.5 * dx) < 1e-9) & (np.abs(x[:, 1] - 2.5 * dx) < 1e-9))[0])
    x = x.copy()
    x[a, 0] += 0.4 * dx                     # |x_a - x_b| = 0.6 dx, line of centres along x
    u = np.zeros_like(x)
    u[a] = [2.0, 0.3]
    u[b] = [-1.0, -0.1]
    out, n = _collide(x, u, np.zeros(len(x), dtype=np.int8), dom, dx, distance=0.9,
                      restitution=e)
    assert n == 1
    rel0, rel1 = u[a] - u[b], out[a] - out[b]
    assert rel1[0] == pytest.approx(-e * rel0[0], abs=1e-12)       # normal: -e times
    assert rel1[1] == pytest.approx(rel0[1], abs=1e-12)            # tangential: kept
    np.testing.assert_allclose(out[a] + out[b], u[a] + u[b], atol=1e-12)   # momentum
    others = np.setdiff1d(np.arange(len(x)), [a, b])
    assert np.array_equal(out[others], u[others])


def test_separating_particles_do_not_collide():
    """The same close pair moving apart: nothing changes (the model acts on approach only)."""
    dx = 0.1
    x, dom = _lattice(6, dx)
    x = x.copy()
    a = int(np.argmin(np.linalg.norm(x - [2.5 * dx, 2.5 * dx], axis=1)))
    b = int(np.argmin(np.linalg.norm(x - [3.5 * dx, 2.5 * dx], axis=1)))
    x[a, 0] += 0.4 * dx
    u = np.zeros_like(x)
    u[a], u[b] = [-1.0, 0.0], [1.0, 0.0]
    out, n = _collide(x, u, np.zeros(len(x), dtype=np.int8), dom, dx)
    assert n == 0 and np.array_equal(out, u)


def test_a_fluid_particle_stops_at_a_wall_and_the_wall_stays():
    """A row of wall particles (at rest) and one fluid particle 0.5 dx above one of them,
    falling onto it with a sideways velocity: inelastic, its velocity along the line of centres
    is removed and the sideways one kept; the walls keep their (mirror) velocities."""
    dx = 0.1
    x, dom = _lattice(6, dx)
    wall = x[:, 1] < dx                       # the bottom row: walls
    keep = wall | (np.abs(x[:, 1] - 3.5 * dx) < 1e-9)   # and a row far above as fluid
    x, wall = x[keep].copy(), wall[keep]
    k = int(np.flatnonzero(~wall)[2])
    below = int(np.argmin(np.where(wall, np.abs(x[:, 0] - x[k, 0]), np.inf)))
    x[k] = x[below] + [0.0, 0.5 * dx]
    kind = np.where(wall, 1, 0).astype(np.int8)
    u = np.zeros_like(x)
    u[k] = [0.7, -3.0]
    u[wall] = [0.0, 5.0]                      # a wall particle's mirror velocity: not used
    out, n = _collide(x, u, kind, dom, dx, distance=0.9, restitution=0.0)
    assert n >= 1
    assert out[k, 1] == pytest.approx(0.0, abs=1e-12)
    assert out[k, 0] == pytest.approx(0.7, abs=1e-12)
    assert np.array_equal(out[wall], u[wall])


def test_bad_collision_options_name_the_key():
    from taichi_sph2.effects.collision import Collision

    for kw, says in (({"distance": 1.0}, "distance"), ({"restitution": 2.0}, "restitution"),
                     ({"sweeps": 0}, "sweeps")):
        with pytest.raises(ValueError, match=says):
            Collision(**kw)


def test_sparse_guard_is_the_kernel_sum_below_its_fraction():
    """A lattice disk with a gap cut in it and a few loose particles outside: the detection
    with ``sparse`` is the detection without it plus exactly the fluid particles whose kernel
    sum, by brute force over all pairs, is at or below ``sparse`` times the lattice's; a deep
    particle's sum is the lattice's."""
    from taichi_sph2.effects.free_surface import detect, lattice_density, lattice_lambda
    from taichi_sph2.kernels import KERNELS
    from taichi_sph2.particles.domain import Domain
    from taichi_sph2.scenes.elliptical_drop import lattice_disk

    dx = 0.1
    x = lattice_disk(1.0, dx)
    x = x[~((x[:, 0] > 0.2) & (x[:, 0] < 0.55) & (np.abs(x[:, 1]) < 0.35))]   # a gap
    rng = np.random.default_rng(7)
    loose = np.c_[1.25 + 0.12 * rng.random(4), 0.3 * rng.random(4)]
    x = np.vstack([x, loose])
    V = np.full(len(x), dx * dx)
    kernel = KERNELS["wendland_c2"](2, 1.2)
    h = 1.2 * dx
    lay = _layout(x, V, Domain(2, (-2, -2), (4, 4), (False, False)), dx)
    a0, s0 = lattice_lambda(kernel, h, dx, 2), lattice_density(kernel, h, dx, 2)
    kind = np.zeros(len(x), dtype=np.int8)
    plain, _, _ = detect(lay, kind, a0)
    guarded, _, _ = detect(lay, kind, a0, sparse=0.75, s0=s0)
    r = np.linalg.norm(x[:, None, :] - x[None, :, :], axis=2)
    s = (dx * dx * kernel.w_np(r, h) * (r < kernel.support_radius(h))).sum(axis=1)
    np.testing.assert_array_equal(guarded, plain | (s <= 0.75 * s0))
    deep = (np.linalg.norm(x, axis=1) < 0.5) & (x[:, 0] < -0.05)   # a support away from the gap
    np.testing.assert_allclose(s[deep], s0, rtol=1e-12)
    assert guarded[-4:].all()


def test_body_front_leaves_the_spray_out():
    """A lattice block of width 1 and two particles 0.3 ahead of it: the body's front is the
    block's last column; a chain of particles 1.4 dx apart is still the body."""
    from taichi_sph2.analytic.dam_break import body_front
    from taichi_sph2.particles.lattice import lattice

    dx = 0.05
    block = lattice([20, 10], dx)
    spray = np.array([[1.3, 0.02], [1.35, 0.03]])
    xf, n = body_front(np.vstack([block, spray]), 1.5 * dx)
    assert xf == pytest.approx(block[:, 0].max()) and n == len(block)
    chain = np.c_[block[:, 0].max() + 1.4 * dx * np.arange(1, 4), np.full(3, 0.5 * dx)]
    xf, n = body_front(np.vstack([block, chain]), 1.5 * dx)
    assert xf == pytest.approx(chain[-1, 0]) and n == len(block) + 3


@pytest.mark.slow
def test_the_dam_break_runs_the_collapse_and_its_front_follows_the_experiment(tmp_path):
    """``python -m taichi_sph2 scene=dam_break`` (about 60 s): no breakdown before T = 2.5, and
    its front (the main body's leading edge) is on average within the issue's 10 % of
    Koshizuka & Oka's experiment over T = 0.2-2.5; the spray front is never behind it.

    What holds on every machine, not only on the one the numbers were made on (issue #37):
    after T ~ 1.5 the run is chaotic (some 500 of the 1250 fluid particles collide in every
    step), so the front at one instant, and whether the run survives the impact on the far
    wall near T = 3, depend on the last bits. Over 10 trajectories of this command (NumPy's
    AVX-512 and AVX2 paths, 1e-12 dx nudges of the layout; docs/results.md) the front at T = 2
    lay between +1.5 % and +14.3 % of the experiment's, 8 broke down between T = 2.73 and 3.07
    (2 ended ok at T = 3.1), and the mean excess over T = 0.2-2.5 lay between +5.8 % and +8.1 %:
    that mean, and no breakdown before T = 2.5, are what this test asserts. It runs the
    command as it is: another ``t_end`` is another CFL step, another trajectory (0.1 % shorter
    steps broke down at T = 2.31)."""
    from helpers import run_job
    from tolerances import FS_DAM_FRONT_REL, FS_DAM_T_OK

    from taichi_sph2.analytic.dam_break import front_at

    res, m = run_job(tmp_path, ["scene=dam_break", "output.snapshots=false"])
    reason = res.get("info", {}).get("reason")
    assert res["status"] in ("ok", "diverged"), reason
    assert m["T"].iloc[-1] >= (3.09 if res["status"] == "ok" else FS_DAM_T_OK), reason
    T = np.linspace(0.2, FS_DAM_T_OK, 47)
    excess = np.interp(T, m["T"], m["front"]) / np.array([float(front_at(t, "ko_exp"))
                                                          for t in T]) - 1.0
    assert abs(excess.mean()) < FS_DAM_FRONT_REL, excess.mean()
    assert (m["front_spray"] >= m["front"] - 1e-12).all()
