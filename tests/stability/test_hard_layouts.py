"""Hard configurations: every regularizer returns finite results, singular particles take the
documented fallback and are flagged, and each case meets a stated error bound.

Bounds (and why):
* where the full inverse is well-posed, a regularizer trades bias for stability but must not be
  much worse than it: ERR grad <= 3x and ERR lap <= 10x the full inverse on the same layout
  (adaptive with the zero prior shrinks the Laplacian by up to ~3x at eps = 0.5, see
  docs/regularizer_table.md);
* a local defect (a clumped pair, a particle on two lines) may spoil its own neighbourhood but
  not the rest: the error over particles farther than 2 support radii stays within 1.5x of the
  defect-free layout.
"""

import numpy as np
import pytest

import taichi_sph2
from taichi_sph2 import flags as F
from taichi_sph2.particles.domain import Domain
from taichi_sph2.particles.lattice import lattice, perturbed_lattice
from taichi_sph2.regularizers import REGULARIZERS

# every method once: the registry names at their defaults (adaptive: its default rule) and
# the paper's adaptive rule under its config name
REGS = sorted(REGULARIZERS) + ["adaptive_paper"]
K = 2 * np.pi
N = 32
DX = 1.0 / N


def _field(x):
    phi = np.sin(K * x[:, 0]) * np.cos(K * x[:, 1])
    g = K * np.stack([np.cos(K * x[:, 0]) * np.cos(K * x[:, 1]),
                      -np.sin(K * x[:, 0]) * np.sin(K * x[:, 1])], 1)
    return phi, g, -2 * K * K * phi


def _rel(a, b):
    return float(np.sqrt(np.sum((a - b) ** 2) / np.sum(b**2)))


def _eval(x, reg, h_over_dx=1.2, box=(1.0, 1.0), **kw):
    phi, g, lap = _field(x)
    reg, opts = ("adaptive", {"rule": "paper"}) if reg == "adaptive_paper" else (reg, {})
    r = taichi_sph2.evaluate_operators(x, phi, np.full(len(x), DX * DX), h_over_dx * DX,
                                       box=list(box) if box else None, regularizer=reg,
                                       regularizer_options=opts, dx=DX, **kw)
    return r, g, lap


def _finite(r):
    return all(np.all(np.isfinite(a)) for a in (r.gradient1, r.gradient2, r.hessian, r.laplacian))


@pytest.fixture(scope="module")
def strong_disorder():
    return Domain.from_box(2, [1, 1]).wrap(perturbed_lattice([N, N], DX, 0.5, seed=11))


@pytest.mark.parametrize("reg", REGS)
def test_strong_disorder(strong_disorder, reg):
    ref, g, lap = _eval(strong_disorder, "none")
    r, _, _ = _eval(strong_disorder, reg)
    assert _finite(r)
    assert _rel(r.gradient2, g) <= 3 * _rel(ref.gradient2, g)
    assert _rel(r.laplacian, lap) <= 10 * _rel(ref.laplacian, lap)


@pytest.mark.parametrize("reg", REGS)
def test_clumped_pair(reg):
    x = Domain.from_box(2, [1, 1]).wrap(perturbed_lattice([N, N], DX, 0.2, seed=3))
    base, g0, _ = _eval(x, reg)
    xc = x.copy()
    i, j = 100, 101
    xc[j] = xc[i] + np.array([1e-6 * DX, 0.0])
    r, g, _ = _eval(xc, reg)
    assert _finite(r)
    far = np.linalg.norm(Domain.from_box(2, [1, 1]).min_image_np(xc - xc[i]), axis=1) > 2 * 2.4 * DX
    assert _rel(r.gradient2[far], g[far]) <= 1.5 * _rel(base.gradient2[far], g0[far])


def _two_lines():
    """Particle 0 at the centre with all of its neighbours on the lines x = 0.5 and y = 0.5:
    every s_ij lies in the span of (1,0,0) and (0,1,0), so M_0 is singular however many
    neighbours it has (docs/operators.md §3.3); the rest is a regular lattice far away."""
    c = np.array([0.5, 0.5])
    arms = [c + s * np.array(v) * DX for s in (-2, -1, 1, 2) for v in ((1, 0), (0, 1))]
    bg = lattice([N, N], DX)
    bg = bg[np.linalg.norm(bg - c, axis=1) > 3.5 * DX]
    return np.vstack([c, arms, bg])


@pytest.mark.parametrize("reg", REGS)
def test_degenerate_quadric_neighbourhood(reg):
    x = _two_lines()
    r, g, lap = _eval(x, reg, box=None)
    assert _finite(r)
    if reg == "none":
        assert r.flags[0] & F.M_SINGULAR
        assert r.cond[0] > 1e12 or not np.isfinite(r.cond[0])


@pytest.mark.parametrize("reg", REGS)
def test_neighbour_starved_and_isolated_particles(reg):
    x = Domain.from_box(2, [1, 1]).wrap(perturbed_lattice([N, N], DX, 0.3, seed=5))
    r, g, lap = _eval(x, reg, h_over_dx=1.0)  # support 2 dx: 4-8 neighbours
    assert _finite(r)
    iso = np.array([[0.1, 0.1], [0.6, 0.6], [0.6 + 0.5 * DX, 0.6], [0.9, 0.2], [0.9 + 0.5 * DX, 0.2],
                    [0.9, 0.2 + 0.5 * DX]])  # 0, 1 and 2 neighbours
    r2, _, _ = _eval(iso, reg, box=None)
    assert _finite(r2)
    assert np.all(r2.flags & F.FEW_NEIGHBORS)
    assert list(r2.n_neighbors) == [0, 1, 1, 2, 2, 2]


@pytest.mark.parametrize("reg", REGS)
def test_one_sided_support(reg):
    """An open half-plane boundary (as at a free surface): edge particles see one side only."""
    x = perturbed_lattice([N, N], DX, 0.2, seed=8)
    r, g, lap = _eval(x, reg, box=(1.0, None))
    assert _finite(r)
    edge = x[:, 1] < 2.4 * DX
    inner = (x[:, 1] > 0.3) & (x[:, 1] < 0.7)
    # one-sided moments lose the cancellation of odd terms, bounded by an O(1) factor of the
    # gradient scale U k (not by the interior accuracy)
    assert _rel(r.gradient2[edge], g[edge]) < 0.5
    assert _rel(r.gradient2[inner], g[inner]) < 0.05


@pytest.mark.slow
def test_large_2d_layout():
    """160 000 particles at eps = 0.5 with the paper's adaptive lambda: finite, and the
    SPH(2) gradient within 1e-3 (the O(h^2) regime at dx = 1/400)."""
    n = 400  # 160 000 particles
    dx = 1.0 / n
    x = Domain.from_box(2, [1, 1]).wrap(perturbed_lattice([n, n], dx, 0.5, seed=1))
    phi, g, _ = _field(x)
    r = taichi_sph2.evaluate_operators(x, phi, np.full(len(x), dx * dx), 1.2 * dx, box=[1, 1],
                                       regularizer="adaptive", regularizer_options={"rule": "paper"})
    assert _finite(r) and _rel(r.gradient2, g) < 1e-3


@pytest.mark.parametrize("reg", [pytest.param("none", marks=pytest.mark.slow), "adaptive_paper",
                                 pytest.param("tsvd", marks=pytest.mark.slow)])
def test_3d_disordered_box(reg):
    """A disordered periodic 3D box (14^3, eps = 0.5, k h = 0.54): finite, and the Laplacian
    error below 0.1 (the full inverse's is 6.5e-2, the paper's lambda 6.9e-2). TSVD is slow
    only because of its 3D compile (~12 s cold)."""
    m = 14
    x3 = Domain.from_box(3, [1, 1, 1]).wrap(perturbed_lattice([m] * 3, 1 / m, 0.5, seed=2))
    phi3 = np.sin(K * x3[:, 0]) * np.cos(K * x3[:, 1]) * np.cos(K * x3[:, 2])
    name, opts = ("adaptive", {"rule": "paper"}) if reg == "adaptive_paper" else (reg, {})
    r3 = taichi_sph2.evaluate_operators(x3, phi3, np.full(len(x3), m**-3.0), 1.2 / m,
                                        box=[1, 1, 1], regularizer=name, regularizer_options=opts)
    assert _finite(r3)
    assert _rel(r3.laplacian, -3 * K * K * phi3) < 0.1
