"""Hydra configuration: every option composes and validates, every scene x regularizer runs
at debug=tiny, launchers produce labelled run directories, bad overrides are rejected with the
key named and nothing written, and a lambda sweep compiles once."""

import json
import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from omegaconf import OmegaConf

from helpers import CONF, compose_cfg, run_job
from tolerances import TINY_ERR_MAX, TINY_ERR_MAX_3D, TINY_RATIO
from taichi_sph2.config.build import build_spec

ROOT = Path(CONF).parent


def _options(group):
    return sorted(p.stem for p in (Path(CONF) / group).glob("*.yaml"))


def _expect(expected, got, where):
    """Every value the option file sets (interpolations aside) arrives unchanged in the spec."""
    if isinstance(expected, dict):
        for k, v in expected.items():
            assert isinstance(got, dict) and k in got, f"{where}.{k} missing from the spec"
            _expect(v, got[k], f"{where}.{k}")
    elif not (isinstance(expected, str) and "${" in expected):
        got = list(got) if isinstance(got, tuple) else got
        assert got == expected, f"{where}: spec has {got!r}, the option file {expected!r}"


def _spec_value(spec, rt, group, key):
    """Where build_spec puts ``group.key`` of the composed config."""
    if group == "scene":
        return spec.scene if key == "name" else (spec.effects if key == "effects"
                                                 else spec.scene_params[key])
    if group == "regularizer":
        return spec.regularizer if key == "name" else spec.regularizer_options.get(key)
    if group == "kernel":
        return spec.kernel if key == "name" else getattr(spec, key)
    if group == "support":
        return spec.support[0] if key == "name" else spec.support[1].get(key)
    if group == "projection":  # a projection is the scene's PPE effect
        for name in ("exact", "orthogonal"):
            if f"{name}_projection" in spec.effects:
                return name if key == "name" else spec.effects[f"{name}_projection"].get(key)
        return "approximate" if key == "name" else None
    if group == "hyperviscosity":  # the hyperviscosity effect after the viscous predictor
        hv = spec.effects.get("hyperviscosity")
        if key == "name":
            return "none" if hv is None else "sph2_8" if "nu8" in hv else "sph2"
        return 0.0 if hv is None else hv.get(key, 0.0)   # the other option's key stays 0
    return getattr({"time": spec.time, "runtime": rt}.get(group, spec), key)


@pytest.mark.parametrize("group", ["scene", "regularizer", "kernel", "time", "output", "runtime",
                                   "neighbors", "support", "projection", "hyperviscosity"])
def test_every_option_composes_and_validates(group):
    """Each option file composes, validates, and every value it sets reaches the run spec."""
    # scene=taylor_green picks the orthogonal projection, which replaces the PPE effects its file
    # lists; with the approximate projection every effect of every scene file stays as listed
    extra = ["projection=approximate"] if group == "scene" else []
    for option in _options(group):
        spec, rt = build_spec(compose_cfg([f"{group}={option}", *extra]))
        path = Path(CONF) / group / f"{option}.yaml"
        own = OmegaConf.to_container(OmegaConf.load(path))
        own.pop("defaults", None)
        if path.read_text().startswith("# @package _global_"):   # scene=taylor_green: global,
            own = own[group]                                    # its own keys under scene:
        assert own, option
        for key, value in own.items():
            _expect(value, _spec_value(spec, rt, group, key), f"{group}={option}: {key}")


def _sweep_params(cfg):
    """Swept values per key: a choice list (``a,b,c``), or for an Optuna range
    (``tag(log, interval(lo, hi))``) its lower bound."""
    params = cfg.hydra.sweeper.params
    out = {}
    for k, v in (params or {}).items():
        rng = re.search(r"interval\(\s*([^,\s]+)\s*,", str(v))
        out[k] = [rng.group(1)] if rng else str(v).split(",")
    return out


@pytest.mark.parametrize("group", [pytest.param("experiment", marks=pytest.mark.slow), "sweep",
                                   "launcher", "debug"])   # experiment: 19 s, in the slow tier
def test_overlays_compose(group):
    """Experiments and sweeps: every swept regularizer is an option of the group, and the first
    point of the sweep composes, validates and carries each swept value into the spec;
    experiments select their scene. Launchers select their plugin and set the Taichi thread
    count (the one exported to the job, where exported). debug=tiny is a few hundred
    particles and a few steps."""
    regs = set(_options("regularizer"))
    for option in _options(group):
        if group == "launcher" and option == "ray":
            pytest.importorskip("hydra_plugins.hydra_ray_launcher")
        cfg = compose_cfg([f"{group}={option}"], hydra=True)
        spec, rt = build_spec(compose_cfg([f"{group}={option}"]))
        params = _sweep_params(cfg)
        if group == "sweep":
            assert params and str(cfg.hydra.mode) == "RunMode.MULTIRUN", option
        if group == "experiment":
            text = (Path(CONF) / group / f"{option}.yaml").read_text()
            assert f"override /scene: {spec.scene}" in text
        assert set(params.get("regularizer", [])) <= regs, option
        if params:
            first = [f"{k}={v[0]}" for k, v in params.items()]
            spec, rt = build_spec(compose_cfg([f"{group}={option}", *first]))
            for k, v in params.items():
                g, _, key = k.partition(".")
                got = _spec_value(spec, rt, g, key or "name")
                if key:
                    assert float(got) == float(v[0]), (option, k, got)
                else:  # a config group choice: the option's own name
                    assert got == compose_cfg([f"{g}={v[0]}"])[g].name, (option, k, got)
        if group == "launcher":
            plugin = {"joblib": "JoblibLauncher", "submitit_local": "submitit_launcher.LocalLauncher",
                      "slurm": "submitit_launcher.SlurmLauncher", "ray": "RayLauncher"}[option]
            assert cfg.hydra.launcher._target_.endswith(plugin), cfg.hydra.launcher._target_
            threads = cfg.hydra.job.env_set.get("TI_CPU_MAX_NUM_THREADS")
            assert rt.cpu_max_num_threads is not None
            assert threads is None or int(threads) == rt.cpu_max_num_threads
        if group == "debug":
            for scene in SCENES:  # each scene's own tiny sizes (conf/debug_scene/)
                sp, _ = build_spec(compose_cfg([f"{group}={option}", f"scene={scene}"]))
                n = (sp.scene_params["n"] if sp.scene == "static_disorder"
                     else round(2.0 / sp.scene_params["dx"])) ** sp.scene_class.dim
                assert n <= 512 and sp.scene_params["t_end"] / sp.time.dt <= 10, (n, scene)


@pytest.mark.parametrize("option", _options("experiment"))
def test_experiment_names_its_study(option):
    """An experiment's ``study:`` names its run directory (runs/<study>/...): config.yaml's own
    default ``study: ${scene.name}`` must not override it."""
    text = (Path(CONF) / "experiment" / f"{option}.yaml").read_text()
    own = OmegaConf.load(Path(CONF) / "experiment" / f"{option}.yaml").get("study")
    cfg = compose_cfg([f"experiment={option}"], hydra=True)
    assert own is None or cfg.study == own, (option, cfg.study, text.splitlines()[1])
    assert str(cfg.hydra.run.dir).startswith(f"runs/{cfg.study}/")


SCENES = _options("scene")
from taichi_sph2.regularizers import REGULARIZERS  # noqa: E402

REGS = sorted(REGULARIZERS) + ["adaptive_paper"]  # adaptive's default rule is kalman
# default tier: each scene once, with a regularizer of another family each; slow: all pairs
PAIRS = [("static_disorder", "adaptive_paper"), ("taylor_green", "adaptive"),
         ("taylor_green_kinematic", "evidence_pooled"), ("taylor_green_shifted", "conditioning"),
         ("abc_flow_kinematic", "fixed")]  # 3D
ALL_PAIRS = [pytest.param(s, r, marks=pytest.mark.slow) for s in SCENES for r in REGS
             if (s, r) not in PAIRS]


@pytest.fixture(scope="module")
def full_inverse_tiny(tmp_path_factory):
    """The full inverse (regularizer=none) at debug=tiny on each scene, run once per module."""
    runs = {}

    def get(scene):
        if scene not in runs:
            runs[scene] = run_job(tmp_path_factory.mktemp(f"fi_{scene}"),
                                  [f"scene={scene}", "regularizer=none", "debug=tiny"])
        return runs[scene]

    return get


@pytest.mark.parametrize("scene,reg", PAIRS + ALL_PAIRS)
def test_debug_tiny_run_stays_ok_with_bounded_errors(tmp_path, full_inverse_tiny, scene, reg):
    """debug=tiny (dx = 0.125, 5 steps; static: n = 12): the well-conditioned tiny layout must
    run ok, every error metric finite, below TINY_ERR_MAX and within TINY_RATIO of the full
    inverse's on the same scene (a regularizer trades a little bias, docs/regularizers.md).
    The 3D ABC flow's tiny layout is coarser (dx = 0.25): TINY_ERR_MAX_3D."""
    dim = build_spec(compose_cfg([f"scene={scene}"]))[0].scene_class.dim
    err_max = TINY_ERR_MAX_3D if dim == 3 else TINY_ERR_MAX
    ref_res, ref = full_inverse_tiny(scene)
    assert ref_res["status"] == "ok", ref_res["info"]
    result, m = run_job(tmp_path, [f"scene={scene}", f"regularizer={reg}", "debug=tiny"])
    assert result["status"] == "ok", (scene, reg, result["info"])
    assert result["config"]["regularizer"]["name"] == reg.replace("_paper", "")
    assert len(m) == len(ref) and np.allclose(m["t"], ref["t"])
    cols = [c for c in ref.columns if c.startswith(("err_", "linf"))]
    if not cols:  # no exact solution (the cavity): its reference comparison, finite and bounded
        own = [c for c in ref.columns if c.startswith("ghia_")]
        assert own, scene
        for c in own:
            assert np.all(np.isfinite(m[c])) and m[c].max() < 1.0, (reg, c)
        return
    assert "err_lap_vx" in cols and "err_grad_vx" in cols
    if len(m) > 1:  # dynamic scenes: p = 0 before the first solve (err_p = 1 at t = 0)
        ref, m = ref[ref["t"] > 0], m[m["t"] > 0]
    for c in cols:
        for frame, who in ((ref, "none"), (m, reg)):
            assert np.all(np.isfinite(frame[c])) and frame[c].max() < err_max, (who, c)
        assert np.all(m[c] <= TINY_RATIO * ref[c] + 1e-12), (c, m[c].max(), ref[c].max())


def _cli(args, cwd, env=None):
    e = {**os.environ, "TI_SKIP_VERSION_CHECK": "ON", **(env or {})}
    return subprocess.run([sys.executable, "-m", "taichi_sph2", *args], cwd=cwd, env=e,
                          capture_output=True, text=True, timeout=600)


# slow: test_outputs.py::test_joblib_sweep_prints_the_summary_and_exits_1 launches joblib in
# the default tier already
@pytest.mark.parametrize("launcher", [pytest.param("joblib", marks=pytest.mark.slow),
                                      pytest.param("submitit_local", marks=pytest.mark.slow)])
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
    ("projection.solver=direct", "projection.solver"),  # the approximate PPE takes no solver
    ("projection.shift=0.03", "projection.shift"),      # ... and no shift
    ("projection.divergence=gmls", "projection.divergence"),  # ... nor a divergence
])
def test_bad_override_names_the_key_and_writes_nothing(tmp_path, override, key):
    args = [override, f"hydra.run.dir={tmp_path}/run"]
    if override.startswith("regularizer.lam"):
        args.insert(0, "regularizer=fixed")
    if override.startswith("projection."):   # the approximate projection's PPE takes none of these
        args.insert(0, "projection=approximate")
    out = _cli(args, cwd=tmp_path)
    assert out.returncode != 0
    assert key in out.stderr
    assert not (tmp_path / "run").exists()


@pytest.mark.slow   # default tier under 3 min on the 2-core machine (tiering of 2026-12-20)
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
    logs = list((tmp_path / "a" / "0").glob("*.log"))  # named after hydra.job.name
    assert len(logs) == 1, logs
    log = logs[0].read_text()
    assert "pipeline: layout -> exact_operators" in log and "allocated: " in log
    sweep = _cli(["-m", *common, "regularizer.lam=1e-6,1e-1",
                  f"hydra.sweep.dir={tmp_path}/b"], cwd=tmp_path, env=env)
    assert sweep.returncode == 0, sweep.stderr[-2000:]
    after = sorted(p.name for p in cache.rglob("*") if p.is_file() and "lock" not in p.name)
    assert [f for f in after if f.endswith(".tic")] == [f for f in files if f.endswith(".tic")]
    assert len(list((tmp_path / "b").glob("*/result.json"))) == 2


def test_pyproject_lists_every_package():
    """The explicit package list in pyproject.toml (needed to ship conf/ and analysis/ inside
    taichi_sph2) names every package directory of the source tree, under the name its
    package-dir mapping gives it."""
    import tomllib

    st = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]
    listed = set(st["packages"])
    roots = {"taichi_sph2": "taichi_sph2", **st.get("package-dir", {})}  # name -> folder
    found = {".".join([name, *p.parent.relative_to(ROOT / folder).parts])
             for name, folder in roots.items() for p in (ROOT / folder).rglob("__init__.py")}
    assert {"taichi_sph2.operators", "taichi_sph2.conf"} <= found
    assert found <= listed, sorted(found - listed)


def test_config_and_scene_classes_import_no_taichi():
    """The schema imports every scene module (their configs); validation stays NumPy-only."""
    code = ("import sys; import taichi_sph2.config.schema as s; s.register(); "
            "import taichi_sph2.config.build; from taichi_sph2.scenes.base import scene_classes; "
            "print(len(scene_classes()), 'taichi' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True,
                         cwd=ROOT)
    n, imported = out.stdout.split()
    assert int(n) >= 3 and imported == "False"


def test_orthogonal_projection_takes_the_group_and_the_effect_options():
    """projection=orthogonal puts one orthogonal_projection where the scene's PPE was, with the
    scene's rho, the group's solver and the options a user set on the effect itself."""
    from taichi_sph2.config.build import build_spec

    spec, _ = build_spec(compose_cfg(["projection=orthogonal", "projection.solver=direct",
                                      "+scene.effects.orthogonal_projection.shift=0.03"]))
    names = list(spec.effects)
    assert names.count("orthogonal_projection") == 1
    assert "pressure_projection" not in names and "pressure_correction" not in names
    assert names.index("orthogonal_projection") < names.index("position_update")
    assert spec.effects["orthogonal_projection"] == {"rho": 1.0, "solver": "direct", "shift": 0.03,
                                                     "divergence": "sph2"}
    spec, _ = build_spec(compose_cfg(["projection=orthogonal", "projection.shift=0.03"]))
    assert spec.effects["orthogonal_projection"] == {"rho": 1.0, "solver": "cg", "shift": 0.03,
                                                     "divergence": "sph2"}
    with pytest.raises(ValueError, match="projection.shift"):
        build_spec(compose_cfg(["projection=orthogonal", "projection.shift=1.5"]))


def test_orthogonal_projection_takes_a_gmls_divergence():
    """projection.divergence=gmls with its degree and support reaches the effect; each key is
    refused, naming it and what it takes, where it does not apply or is out of range."""
    from taichi_sph2.config.build import build_spec

    spec, _ = build_spec(compose_cfg(["projection=orthogonal", "projection.divergence=gmls",
                                      "projection.gmls_order=3", "projection.gmls_support=1.25"]))
    assert spec.effects["orthogonal_projection"] == {
        "rho": 1.0, "solver": "cg", "shift": 1e-3, "divergence": "gmls", "gmls_order": 3,
        "gmls_support": 1.25}
    for bad, says in ((["projection.divergence=mls"], "one of ['sph2', 'gmls']"),
                      (["projection.gmls_order=3"], "only projection.divergence=gmls"),
                      (["projection.divergence=gmls", "projection.gmls_order=9"], "in 1..6"),
                      (["projection.divergence=gmls", "projection.gmls_support=0.5"], ">= 1")):
        with pytest.raises(ValueError, match=says.replace("[", r"\[").replace("]", r"\]")):
            build_spec(compose_cfg(["projection=orthogonal", *bad]))


def test_taylor_green_chooses_its_scheme_and_the_command_line_wins():
    """scene=taylor_green (the default) runs with the support frames, the orthogonal projection
    onto the GMLS divergence and the order-8 hyperviscosity; every other scene keeps the
    groups' defaults; a command-line choice overrides the scene's, and paper_tgv pins the
    paper's scheme (docs/isph.md §1.4)."""
    from taichi_sph2.config.build import build_spec

    spec, _ = build_spec(compose_cfg([]))
    assert spec.scene == "taylor_green" and spec.support[0] == "deformation"
    assert spec.effects["orthogonal_projection"]["divergence"] == "gmls"
    assert "pressure_projection" not in spec.effects and "nu8" in spec.effects["hyperviscosity"]
    for other in ("taylor_green_shifted", "cavity", "taylor_green_kinematic"):
        cfg = compose_cfg([f"scene={other}"])
        assert (cfg.support.name, cfg.projection.name, cfg.hyperviscosity.name) == (
            "fixed", "approximate", "none"), other
    for ov in (["support=fixed", "projection=approximate", "hyperviscosity=none"],
               ["experiment=paper_tgv"]):
        cfg = compose_cfg(ov)
        assert (cfg.support.name, cfg.projection.name, cfg.hyperviscosity.name) == (
            "fixed", "approximate", "none"), ov
        assert "pressure_projection" in build_spec(cfg)[0].effects


def test_hyperviscosity_follows_the_viscous_predictor():
    """hyperviscosity=sph2 (sph2_8) puts one hyperviscosity effect right after the viscous
    predictor (before the support's deformation tracker and the projection), with the group's
    nu4 (nu8); bad values, and the other option's coefficient, name their key."""
    from taichi_sph2.config.build import build_spec

    spec, _ = build_spec(compose_cfg(["hyperviscosity=sph2", "hyperviscosity.nu4=3e-5",
                                      "support=deformation", "projection=orthogonal"]))
    names = list(spec.effects)
    assert names.count("hyperviscosity") == 1
    assert names.index("hyperviscosity") == names.index("viscosity") + 1
    assert names.index("hyperviscosity") < names.index("orthogonal_projection")
    assert spec.effects["hyperviscosity"] == {"nu4": 3e-5}
    assert "hyperviscosity" not in build_spec(compose_cfg(["scene=cavity"]))[0].effects
    assert build_spec(compose_cfg([]))[0].effects["hyperviscosity"] == {"nu8": 2.2e-10}
    spec8, _ = build_spec(compose_cfg(["hyperviscosity=sph2_8", "support=deformation",
                                       "projection=orthogonal"]))
    assert list(spec8.effects) == names and spec8.effects["hyperviscosity"] == {"nu8": 2.2e-10}
    for bad, key in ((["hyperviscosity=sph2", "hyperviscosity.nu4=0"], "hyperviscosity.nu4"),
                     (["hyperviscosity=none", "hyperviscosity.nu4=1e-5"], "hyperviscosity.nu4"),
                     (["hyperviscosity.name=explicit"], "hyperviscosity.name"),
                     (["hyperviscosity=none", "+scene.effects.hyperviscosity.nu4=1e-5"],
                      "hyperviscosity=sph2"),
                     (["hyperviscosity=sph2", "scene=taylor_green_kinematic"],
                      "viscous predictor"),
                     (["hyperviscosity=sph2_8", "hyperviscosity.nu8=-1"], "hyperviscosity.nu8"),
                     (["hyperviscosity=sph2", "hyperviscosity.nu8=1e-10"],
                      "hyperviscosity.nu8=1e-10: hyperviscosity=sph2 takes nu4 "
                      "(use hyperviscosity=sph2_8)"),
                     (["hyperviscosity=sph2_8", "hyperviscosity.nu4=1e-5"],
                      "hyperviscosity=sph2_8 takes nu8 (use hyperviscosity=sph2)"),
                     (["hyperviscosity=none", "hyperviscosity.nu8=1e-10"], "takes no coefficient")):
        with pytest.raises(ValueError, match=re.escape(key)):
            build_spec(compose_cfg(bad))
