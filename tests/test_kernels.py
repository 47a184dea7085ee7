"""Kernel normalisation, derivative and gradient moments; Taichi vs NumPy shape functions."""

import numpy as np
import pytest
import taichi as ti

from taichi_sph2.kernels import KERNELS, make_kernel
from taichi_sph2.particles.lattice import lattice
from tolerances import QUADRATURE_REL

CASES = [(name, dim) for name in KERNELS for dim in (2, 3)]


def _lattice_around_origin(dim, dx, radius):
    m = int(np.ceil(radius / dx)) + 1
    pts = lattice([2 * m + 1] * dim, dx, lower=[-(m + 0.5) * dx] * dim)
    return pts


@pytest.mark.parametrize("name,dim", CASES)
def test_normalisation_by_quadrature(name, dim):
    """sum_j V w(|r_j|) = 1 on a fine lattice (h/dx = 4), i.e. int w dV = 1."""
    k = make_kernel(name, dim)
    h, dx = 1.0, 0.25
    pts = _lattice_around_origin(dim, dx, k.support_radius(h))
    total = np.sum(k.w_np(np.linalg.norm(pts, axis=1), h)) * dx**dim
    assert abs(total - 1.0) < QUADRATURE_REL


@pytest.mark.parametrize("name,dim", CASES)
def test_gradient_moment_is_identity(name, dim):
    """sum_j V grad w_ij (x) r_ij = I (the first-order consistency the correction restores)."""
    k = make_kernel(name, dim)
    h, dx = 1.0, 0.125  # h/dx = 8: the cubic spline's kinked gradient needs the finer rule
    r = _lattice_around_origin(dim, dx, k.support_radius(h))
    rn = np.linalg.norm(r, axis=1)
    keep = rn > 0
    r, rn = r[keep], rn[keep]
    gw = -k.dwdr_np(rn, h)[:, None] * r / rn[:, None]
    A = np.einsum("ja,jb->ab", gw, r) * dx**dim
    assert np.abs(A - np.eye(dim)).max() < QUADRATURE_REL


@pytest.mark.parametrize("name,dim", CASES)
def test_derivative_matches_finite_difference_and_support(name, dim):
    k = make_kernel(name, dim)
    h = 0.7
    r = np.linspace(0.01, k.support_radius(h) * 1.1, 400)
    eps = 1e-6
    fd = (k.w_np(r + eps, h) - k.w_np(r - eps, h)) / (2 * eps)
    assert np.allclose(k.dwdr_np(r, h), fd, rtol=1e-6, atol=1e-8 * k.w_np(0.0, h))
    outside = r >= k.support_radius(h)
    assert np.all(k.w_np(r[outside], h) == 0.0) and np.all(k.dwdr_np(r[outside], h) == 0.0)
    assert np.all(k.dwdr_np(r, h) <= 0.0)


@pytest.mark.parametrize("name,dim", CASES)
def test_taichi_and_numpy_shapes_agree(name, dim):
    k = make_kernel(name, dim)

    @ti.kernel
    def evaluate(r: ti.types.ndarray(), h: ti.f64, w: ti.types.ndarray(), dw: ti.types.ndarray()):
        for i in range(r.shape[0]):
            w[i] = k.w(r[i], h)
            dw[i] = k.dwdr(r[i], h)

    h = 0.3
    r = np.linspace(0.0, k.support_radius(h) * 1.2, 257)
    w, dw = np.zeros_like(r), np.zeros_like(r)
    evaluate(r, h, w, dw)
    assert np.allclose(w, k.w_np(r, h), rtol=1e-13, atol=0)
    assert np.allclose(dw, k.dwdr_np(r, h), rtol=1e-13, atol=1e-300)


def test_unknown_kernel_is_rejected():
    with pytest.raises(ValueError, match="wendland_c2"):
        make_kernel("gaussian", 2)
