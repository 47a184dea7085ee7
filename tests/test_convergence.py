"""Measured convergence orders on a smooth periodic field (docs/metrics.md §7.1 table).

phi = sin(2 pi x) cos(2 pi y) on the periodic unit square, h = 1.2 dx, n = 20, 40, 80; the order
is log2(e_40 / e_80) of the relative L2 error over all particles.
"""

import numpy as np
import pytest

import taichi_sph2
from taichi_sph2.particles.domain import Domain
from taichi_sph2.particles.lattice import perturbed_lattice
from tolerances import SLOPE_TOL

K = 2 * np.pi


def _rel(a, b):
    return float(np.sqrt(np.sum((a - b) ** 2) / np.sum(b**2)))


def _errors(eps):
    out = []
    for n in (20, 40, 80):
        dx = 1.0 / n
        x = Domain.from_box(2, [1, 1]).wrap(perturbed_lattice([n, n], dx, eps, seed=n))
        phi = np.sin(K * x[:, 0]) * np.cos(K * x[:, 1])
        grad = K * np.stack(
            [np.cos(K * x[:, 0]) * np.cos(K * x[:, 1]), -np.sin(K * x[:, 0]) * np.sin(K * x[:, 1])], 1
        )
        lap = -2 * K * K * phi
        r = taichi_sph2.evaluate_operators(x, phi, np.full(n * n, dx * dx), 1.2 * dx, box=[1, 1])
        out.append(dict(g1=_rel(r.gradient1, grad), g2=_rel(r.gradient2, grad),
                        fi=_rel(r.laplacian, lap), ni=_rel(r.laplacian_ni, lap),
                        sum=_rel(r.laplacian_sum, lap)))
    return out


def _order(errs, key):
    return float(np.log2(errs[1][key] / errs[2][key]))


@pytest.fixture(scope="module", params=[0.0, 0.2, 0.5], ids=lambda e: f"eps={e}")
def case(request):
    return request.param, _errors(request.param)


def test_second_order_gradient_converges_at_order_two(case):
    eps, errs = case
    assert _order(errs, "g2") > 2 - SLOPE_TOL


def test_full_inverse_laplacian_orders(case):
    eps, errs = case
    expected = 2.0 if eps == 0.0 else 1.0
    assert _order(errs, "fi") > expected - SLOPE_TOL


def test_first_order_gradient_degrades_on_disorder(case):
    eps, errs = case
    order = _order(errs, "g1")
    assert order > 1 - SLOPE_TOL
    if eps > 0:  # disorder: G_i != 0 gives an O(h) term; <grad>(2) removes it
        assert errs[2]["g2"] < errs[2]["g1"]


def test_baselines_fail_where_sph2_does_not(case):
    """Why SPH(2) exists: the no-inverse trace stalls at an O(1) error on disorder, and the
    classical kernel-sum Laplacian has a 3.6 % floor on the lattice and diverges on disorder."""
    eps, errs = case
    if eps == 0.0:
        assert errs[2]["sum"] > 0.03 and abs(_order(errs, "sum")) < 0.5
        assert _order(errs, "ni") > 2 - SLOPE_TOL
    else:
        assert _order(errs, "sum") < -0.5 and errs[2]["sum"] > 1.0
        assert _order(errs, "ni") < 0.5 and errs[2]["ni"] > 5 * errs[2]["fi"]
