"""Settings that would start Taichi and then fail (or be ignored) are rejected before any work,
naming the key and the allowed range: too small or too large an h/dx, scene parameters out
of range, keys no code reads; the CLI prints one ``error:`` line and exits 2."""

import os
import subprocess
import sys

import numpy as np
import pytest

from helpers import compose_cfg
from taichi_sph2.config.build import build_spec
from taichi_sph2.operators import limits
from taichi_sph2.particles.lattice import lattice

GIB = 2.0**30


@pytest.fixture
def eight_gib(monkeypatch):
    """Memory checks against a fixed 8 GiB machine (not the host's RAM)."""
    monkeypatch.setattr(limits, "physical_memory", lambda: 8 * GIB)


def test_lattice_neighbour_counts_by_hand():
    # 2D: 4 points at distance 1, 4 at sqrt(2), 4 at 2, 8 at sqrt(5); 3D: 6 at 1, 12 at sqrt(2)
    assert limits.lattice_neighbors(2, 1.0) == 0
    assert limits.lattice_neighbors(2, 1.2) == 4
    assert limits.lattice_neighbors(2, 1.5) == 8
    assert limits.lattice_neighbors(2, 2.0) == 8  # the points at 2 lie on the support edge
    assert limits.lattice_neighbors(2, 2.4) == 20
    assert limits.lattice_neighbors(3, 1.5) == 18
    assert limits.sph2_unknowns(2) == 5 and limits.sph2_unknowns(3) == 9


@pytest.mark.parametrize("overrides,key", [
    (["kernel.h_over_dx=0.1"], "kernel.h_over_dx"),
    (["kernel.h_over_dx=1.0"], "kernel.h_over_dx"),  # support 2 dx: 8 neighbours < 2 x 5
    (["kernel=quintic_spline", "kernel.h_over_dx=0.6"], "kernel.h_over_dx"),  # 3h = 1.8 dx
    (["scene=static_disorder", "scene.eps=-1"], "scene.eps"),
    (["scene=static_disorder", "scene.eps=1.5"], "scene.eps"),
    (["scene=static_disorder", "scene.n=3"], "scene.n"),
    (["scene.dx=0.3"], "scene.dx"),  # does not divide the box length 2
    (["+scene.tend=1"], "scene.tend"),
    (["+kernel.support=3"], "kernel.support"),
    (["+time.dt_max=1"], "time.dt_max"),
    (["+output.every=1"], "output.every"),
    (["+tend=1"], "tend"),
    (["scheme.hyperviscosity.refactor_cost=-1"], "scheme.hyperviscosity.refactor_cost"),
    (["scheme.projection.factor_precision=f16"], "scheme.projection.factor_precision"),
    (["scene.perturb=-0.1"], "scene.perturb"),
    (["scene.perturb=0.6"], "scene.perturb"),
    (["scene=dam_break", "scene.perturb_seed=-1"], "scene.perturb_seed"),
])
def test_bad_settings_are_rejected_before_any_work(overrides, key, eight_gib):
    with pytest.raises(ValueError, match=key.replace(".", r"\.")):
        build_spec(compose_cfg(overrides))


@pytest.mark.parametrize("overrides,key", [
    (["scene.dx=inf"], "scene.dx"), (["scene.nu=nan"], "scene.nu"),
    (["scene=dam_break", "scene.g=inf"], "scene.g"), (["scene.perturb=inf"], "scene.perturb"),
])
def test_a_value_that_is_not_finite_is_refused_as_such(overrides, key):
    """Issue #42: ``scene.dx=inf`` was refused with "must be > 0", which it is."""
    with pytest.raises(ValueError, match=key.replace(".", r"\.") + "=(inf|nan) must be finite"):
        build_spec(compose_cfg(overrides))


@pytest.mark.parametrize("overrides", [
    ["kernel.h_over_dx=1.05"], ["kernel=quintic_spline", "kernel.h_over_dx=0.7"],
    ["scene=static_disorder", "scene.eps=1"], ["scene=static_disorder", "scene.eps=0"],
    ["scheme=paper", "scheme/reorder=cells", "scheme.reorder.every=2", "scheme.reorder.cell=0.5"],
])
def test_settings_at_the_edge_of_the_range_pass(overrides, eight_gib):
    build_spec(compose_cfg(overrides))


def test_messages_name_the_bound_and_suggest_the_key():
    with pytest.raises(ValueError, match=r"h/dx > 1\b"):
        build_spec(compose_cfg(["kernel.h_over_dx=0.5"]))
    with pytest.raises(ValueError, match=r"did you mean scene\.t_end"):
        build_spec(compose_cfg(["+scene.tend=1"]))


def test_an_h_over_dx_beyond_memory_is_rejected(eight_gib):
    with pytest.raises(ValueError, match=r"kernel\.h_over_dx.*GiB"):
        build_spec(compose_cfg(["kernel.h_over_dx=40"]))


def test_memory_estimate_covers_the_reviewers_allocation():
    # h=10, dx=0.1: numpy failed to allocate one (160801, 160801, 2) f64 array (385 GiB) for H0
    est, what = limits.memory_estimate(2, 100, 2.0 * 100)
    assert est >= 160801**2 * 2 * 8 and "H0" in what


def test_api_rejects_h_with_too_few_neighbours_or_too_much_memory(eight_gib):
    import taichi_sph2

    x = lattice([10, 10], 0.1)
    f, V = np.sin(x[:, 0]), np.full(len(x), 0.01)
    with pytest.raises(ValueError, match=r"h=1e-06.*h/dx > 0\.70"):  # was LinAlgError
        taichi_sph2.evaluate_operators(x, f, V, 1e-6)
    with pytest.raises(ValueError, match=r"h=10.*GiB"):  # was MemoryError (385 GiB)
        taichi_sph2.evaluate_operators(x, f, V, 10.0)


def test_cli_bad_config_exits_2_with_one_line_and_writes_nothing(tmp_path):
    env = {**os.environ, "TI_SKIP_VERSION_CHECK": "ON", "ENABLE_TAICHI_HEADER_PRINT": "0"}
    out = subprocess.run([sys.executable, "-m", "taichi_sph2", "kernel.h_over_dx=0.1",
                          f"hydra.run.dir={tmp_path}/run"], cwd=tmp_path, env=env,
                         capture_output=True, text=True, timeout=600)
    assert out.returncode == 2
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: kernel.h_over_dx"), out.stderr
    assert "Traceback" not in out.stdout + out.stderr
    assert not (tmp_path / "run").exists()


def test_blas_threads_are_limited_and_a_bad_count_is_refused():
    """``runtime.blas_threads`` (1 in the runs' config, None for an API caller) reaches every
    BLAS library under NumPy and SciPy (the wheels each bring an OpenBLAS); a count below 1 is
    refused naming the key."""
    from threadpoolctl import threadpool_info, threadpool_limits

    from taichi_sph2.runtime import RuntimeConfig, limit_blas_threads

    assert build_spec(compose_cfg([]))[1].blas_threads == 1
    assert RuntimeConfig().blas_threads is None
    with threadpool_limits(limits=None):          # restores the pools afterwards
        limit_blas_threads(1)
        pools = [p for p in threadpool_info() if p["user_api"] == "blas"]
        assert pools and all(p["num_threads"] == 1 for p in pools), pools
    for bad in (0, -2, 1.5, True):
        with pytest.raises(ValueError, match="runtime.blas_threads"):
            RuntimeConfig(blas_threads=bad).validate()
    RuntimeConfig(blas_threads=None).validate()
