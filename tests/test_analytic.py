"""The exact Taylor-Green solution: derivatives by finite differences, Navier-Stokes residual."""

import numpy as np

from taichi_sph2.analytic.fields import QuadraticField, SinField
from taichi_sph2.analytic.taylor_green import TaylorGreen

TG = TaylorGreen(U=1.0, nu=1e-3, k=np.pi)
E = 1e-5  # central-difference step: truncation ~E^2 k^3 ~ 3e-9, round-off ~1e-16/E ~ 1e-11


def _fd_grad(f, x, t):
    out = []
    for a in range(2):
        dx = np.zeros(2)
        dx[a] = E
        out.append((f(x + dx, t) - f(x - dx, t)) / (2 * E))
    return np.stack(out, axis=-1)


def test_gradients_hessian_laplacian_match_finite_differences():
    x = np.random.default_rng(0).uniform(-1, 1, size=(50, 2))
    t = 0.37
    u = lambda x, t: TG.velocity(x, t)[:, 0]  # noqa: E731
    assert np.allclose(_fd_grad(u, x, t), TG.grad_u(x, t), atol=1e-8)
    gx = lambda x, t: TG.grad_u(x, t)[:, 0]  # noqa: E731
    gy = lambda x, t: TG.grad_u(x, t)[:, 1]  # noqa: E731
    H = np.stack([_fd_grad(gx, x, t), _fd_grad(gy, x, t)], axis=1)
    xs = TG.x_u(x, t)
    assert np.allclose(xs[:, 0], H[:, 0, 0], atol=1e-7)
    assert np.allclose(xs[:, 1], H[:, 1, 1], atol=1e-7)
    assert np.allclose(xs[:, 2], 2 * H[:, 0, 1], atol=1e-7)
    assert np.allclose(TG.laplacian_u(x, t), xs[:, 0] + xs[:, 1])


def test_navier_stokes_residual_vanishes():
    """du/dt + (u . grad) u + grad p / rho - nu lap u = 0 and div u = 0, by finite differences."""
    x = np.random.default_rng(1).uniform(-1, 1, size=(50, 2))
    t = 0.5
    vel = TG.velocity
    dudt = (vel(x, t + E) - vel(x, t - E)) / (2 * E)
    J = np.stack([_fd_grad(lambda x, t, a=a: vel(x, t)[:, a], x, t) for a in range(2)], axis=1)
    conv = np.einsum("iab,ib->ia", J, vel(x, t))
    gp = _fd_grad(TG.pressure, x, t) / TG.rho
    D2 = 1e-4  # second differences: truncation D2^2 k^4 ~ 1e-6, round-off 1e-16 / D2^2 ~ 1e-8
    lap = np.stack([
        sum((vel(x + d, t)[:, a] - 2 * vel(x, t)[:, a] + vel(x - d, t)[:, a]) / D2**2
            for d in (np.array([D2, 0]), np.array([0, D2])))
        for a in range(2)], axis=1)
    residual = dudt + conv + gp - TG.nu * lap
    assert np.abs(residual).max() < 1e-5
    assert np.abs(np.einsum("iaa->i", J)).max() < 1e-8


def test_kinetic_energy_matches_the_field():
    """E(t) = int (u^2 + v^2) / 2 dA over [-1, 1]^2, by the midpoint rule (exact for this
    trigonometric integrand on a uniform grid)."""
    from taichi_sph2.particles.lattice import lattice

    x = lattice([64, 64], 2 / 64, lower=[-1, -1])
    for t in (0.0, 0.8):
        ke = 0.5 * np.sum(TG.velocity(x, t) ** 2) * (2 / 64) ** 2
        assert np.isclose(ke, TG.kinetic_energy(t), rtol=1e-12)


def test_static_fields_are_consistent():
    x = np.random.default_rng(2).uniform(0, 1, size=(30, 2))
    for f in (SinField(), QuadraticField()):
        phi = lambda x, t, f=f: f.velocity(x)[:, 0]  # noqa: E731
        assert np.allclose(_fd_grad(phi, x, 0.0), f.grad_u(x), atol=1e-7)
        assert np.allclose(f.laplacian_u(x), f.x_u(x)[:, 0] + f.x_u(x)[:, 1])
