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


# --- the 3D ABC flow (docs/metrics.md §1.2) -------------------------------------------------

from taichi_sph2.analytic.abc_flow import AbcFlow  # noqa: E402

ABC = AbcFlow(A=1.0, B=0.7, C=0.4, k=np.pi, nu=1e-2)  # unequal amplitudes: a swapped term shows


def _fd(f, x, t, a):
    """Central difference of ``f(x, t)`` along axis ``a``."""
    d = np.zeros(3)
    d[a] = E
    return (f(x + d, t) - f(x - d, t)) / (2 * E)


def _jac(x, t):
    """J[i, b, a] = d u_b / d x_a by finite differences."""
    return np.stack([_fd(ABC.velocity, x, t, a) for a in range(3)], axis=-1)


def test_abc_flow_is_divergence_free_and_beltrami():
    """div u = 0 and curl u = k u (so u . grad u = grad |u|^2 / 2), by finite differences."""
    x = np.random.default_rng(2).uniform(-1, 1, size=(60, 3))
    t = 0.3
    J = _jac(x, t)
    assert np.abs(np.einsum("iaa->i", J)).max() < 1e-8
    curl = np.stack([J[:, 2, 1] - J[:, 1, 2], J[:, 0, 2] - J[:, 2, 0], J[:, 1, 0] - J[:, 0, 1]], 1)
    assert np.allclose(curl, ABC.k * ABC.velocity(x, t), atol=1e-8)


def test_abc_flow_satisfies_the_momentum_balance_with_its_pressure():
    """du/dt + (u . grad) u + grad p / rho - nu lap u = 0, every term by finite differences
    of the velocity and the pressure (the Laplacian by second differences)."""
    x = np.random.default_rng(3).uniform(-1, 1, size=(60, 3))
    t, rho = 0.4, ABC.rho
    u = ABC.velocity(x, t)
    dudt = (ABC.velocity(x, t + E) - ABC.velocity(x, t - E)) / (2 * E)
    adv = np.einsum("ia,iba->ib", u, _jac(x, t))
    gp = np.stack([_fd(ABC.pressure, x, t, a) for a in range(3)], axis=1)
    h = 1e-4  # second differences: truncation ~h^2 k^4 ~ 1e-6, round-off ~1e-16 / h^2 ~ 1e-8
    lap = sum(ABC.velocity(x + h * np.eye(3)[a], t) - 2 * u + ABC.velocity(x - h * np.eye(3)[a], t)
              for a in range(3)) / h**2
    res = dudt + adv + gp / rho - ABC.nu * lap
    assert np.abs(res).max() < 1e-5 * np.abs(adv).max()
    assert np.allclose(ABC.grad_p(x, t), gp, atol=1e-8)


def test_abc_flow_derivatives_of_u_x_match_finite_differences():
    x = np.random.default_rng(4).uniform(-1, 1, size=(60, 3))
    t = 0.2
    ux = lambda x, t: ABC.velocity(x, t)[:, 0]  # noqa: E731
    g = np.stack([_fd(ux, x, t, a) for a in range(3)], axis=1)
    assert np.allclose(g, ABC.grad_u(x, t), atol=1e-8)
    H = np.stack([np.stack([_fd(lambda y, s: ABC.grad_u(y, s)[:, b], x, t, a) for a in range(3)], 1)
                  for b in range(3)], 1)
    xs = ABC.x_u(x, t)  # (xx, yy, zz, 2xy, 2yz, 2zx)
    want = np.stack([H[:, 0, 0], H[:, 1, 1], H[:, 2, 2], 2 * H[:, 0, 1], 2 * H[:, 1, 2],
                     2 * H[:, 2, 0]], 1)
    assert np.allclose(xs, want, atol=1e-7)
    assert np.allclose(ABC.laplacian_u(x, t), xs[:, 0] + xs[:, 1] + xs[:, 2])


def test_abc_flow_energy_and_peak_speed():
    """Kinetic energy against a lattice quadrature of the field (exact for trigonometric
    polynomials on a full period), and max |u| not exceeded on a fine lattice; A=B=C=1 peaks
    at sqrt(6) (each of the three products sin cos reaches 1/2 at x = y = z = 1/4)."""
    n = 24
    g = -1 + (np.arange(n) + 0.5) * 2 / n
    x = np.stack([a.ravel() for a in np.meshgrid(g, g, g, indexing="ij")], 1)
    t = 0.7
    u = ABC.velocity(x, t)
    ke = 0.5 * ABC.rho * np.mean(np.sum(u**2, 1)) * 8.0
    assert np.isclose(ABC.kinetic_energy(t, 8.0), ke, rtol=1e-12)
    assert np.linalg.norm(u, axis=1).max() <= ABC.umax(t) * (1 + 1e-12)
    assert np.isclose(AbcFlow().umax(0.0), np.sqrt(6.0), rtol=1e-10)
    assert np.isclose(AbcFlow(nu=0.1).F(2.0), np.exp(-0.1 * np.pi**2 * 2.0))
