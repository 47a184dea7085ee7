"""Hydra configuration: every option composes and validates, every scene x regularizer runs
at debug=tiny, launchers produce labelled run directories, bad overrides are rejected with the
key named and nothing written, and a lambda sweep compiles once."""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from helpers import CONF, compose_cfg, run_job
from taichi_sph2.config.build import build_spec

ROOT = Path(CONF).parent


def _options(group):
    return sorted(p.stem for p in (Path(CONF) / group).glob("*.yaml"))


@pytest.mark.parametrize("group", ["scene", "regularizer", "kernel", "time", "output", "runtime",
                                   "neighbors"])
def test_every_option_composes_and_validates(group):
    for option in _options(group):
        spec, rt = build_spec(compose_cfg([f"{group}={option}"]))
        assert spec is not None and rt is not None


@pytest.mark.parametrize("group", ["experiment", "sweep", "launcher", "debug"])
def test_overlays_compose(group):
    for option in _options(group):
        if group == "launcher" and option == "ray":
            pytest.importorskip("hydra_plugins.hydra_ray_launcher")
        cfg = compose_cfg([f"{group}={option}"])
        build_spec(cfg)


SCENES = _options("scene")
from taichi_sph2.regularizers import REGULARIZERS  # noqa: E402

REGS = sorted(REGULARIZERS) + ["adaptive_paper"]  # adaptive's default rule is kalman


@pytest.mark.parametrize("scene", SCENES)
def test_debug_tiny_runs_every_scene_with_every_regularizer(tmp_path, scene):
    for reg in REGS:
        result, m = run_job(tmp_path / reg, [f"scene={scene}", f"regularizer={reg}", "debug=tiny"])
        assert result["status"] in ("ok", "diverged"), (scene, reg, result["info"])
        assert m is not None and len(m) >= 1
        assert result["config"]["regularizer"]["name"] == reg.replace("_paper", "")


def _cli(args, cwd, env=None):
    e = {**os.environ, "TI_SKIP_VERSION_CHECK": "ON", **(env or {})}
    return subprocess.run([sys.executable, "-m", "taichi_sph2", *args], cwd=cwd, env=e,
                          capture_output=True, text=True, timeout=600)


@pytest.mark.parametrize("launcher", ["joblib", "submitit_local"])
def test_two_job_multirun_through_launcher(tmp_path, launcher):
    pytest.importorskip(f"hydra_plugins.hydra_{launcher.split('_')[0]}_launcher")
    out = _cli(["-m", "regularizer=none,adaptive", "scene=taylor_green_kinematic", "debug=tiny",
                f"launcher={launcher}", f"hydra.sweep.dir={tmp_path}/sw"], cwd=tmp_path)
    assert out.returncode == 0, out.stderr[-2000:]
    labels = set()
    for job in ("0", "1"):
        d = tmp_path / "sw" / job
        res = json.loads((d / "result.json").read_text())
        assert res["status"] == "ok" and (d / "metrics.csv").exists()
        overrides = (d / ".hydra" / "overrides.yaml").read_text()
        labels.add(res["config"]["regularizer"]["name"])
        assert f"regularizer={res['config']['regularizer']['name']}" in overrides
    assert labels == {"none", "adaptive"}


@pytest.mark.parametrize("override,key", [
    ("regularizer.lam=-1", "regularizer.lam"),
    ("scene.dx=abc", "scene.dx"),
    ("scene.nxx=3", "nxx"),
    ("kernel=gauss", "kernel"),
    ("runtime.arch=tpu", "runtime.arch"),
])
def test_bad_override_names_the_key_and_writes_nothing(tmp_path, override, key):
    args = [override, f"hydra.run.dir={tmp_path}/run"]
    if override.startswith("regularizer.lam"):
        args.insert(0, "regularizer=fixed")
    out = _cli(args, cwd=tmp_path)
    assert out.returncode != 0
    assert key in out.stderr
    assert not (tmp_path / "run").exists()


def test_lambda_sweep_compiles_once(tmp_path):
    """The second and later jobs of a lambda sweep add nothing to Taichi's offline cache."""
    cache = tmp_path / "ticache"
    env = {"TI_OFFLINE_CACHE_FILE_PATH": str(cache)}
    common = ["scene=static_disorder", "scene.n=12", "regularizer=fixed"]
    first = _cli(["-m", *common, "regularizer.lam=1e-4", f"hydra.sweep.dir={tmp_path}/a"],
                 cwd=tmp_path, env=env)
    assert first.returncode == 0, first.stderr[-2000:]
    files = sorted(p.name for p in cache.rglob("*") if p.is_file() and "lock" not in p.name)
    assert files
    log = (tmp_path / "a" / "0" / "__main__.log").read_text()
    assert "pipeline: layout -> exact_operators" in log and "allocated: " in log
    sweep = _cli(["-m", *common, "regularizer.lam=1e-6,1e-5,1e-3,1e-2,1e-1",
                  f"hydra.sweep.dir={tmp_path}/b"], cwd=tmp_path, env=env)
    assert sweep.returncode == 0, sweep.stderr[-2000:]
    after = sorted(p.name for p in cache.rglob("*") if p.is_file() and "lock" not in p.name)
    assert [f for f in after if f.endswith(".tic")] == [f for f in files if f.endswith(".tic")]
    assert len(list((tmp_path / "b").glob("*/result.json"))) == 5


def test_pyproject_lists_every_package():
    """The explicit package list in pyproject.toml (needed to ship conf/ as taichi_sph2.conf)
    names every package directory of the source tree."""
    import tomllib

    listed = set(tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]["packages"])
    found = {".".join(p.parent.relative_to(ROOT).parts) for p in (ROOT / "taichi_sph2").rglob("__init__.py")}
    found |= {"analysis", "taichi_sph2.conf"}
    found = {f for f in found if "conf" not in f or f == "taichi_sph2.conf"}
    assert found <= listed
