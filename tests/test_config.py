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


def _node(cfg, group):
    """The composed node of ``group`` (``scheme/support`` -> ``cfg.scheme.support``)."""
    node = cfg
    for part in group.split("/"):
        node = node[part]
    return node


def _constructor_kwargs(node) -> dict:
    """The keywords Hydra hands the node's class (instantiated as a partial, so nothing runs):
    what a value set in an option file must reach, unchanged."""
    from hydra.utils import instantiate

    return dict(instantiate(node, _partial_=True, _recursive_=False).keywords)


def _expect(expected, got, where):
    """Every value the option file sets (interpolations aside) arrives unchanged."""
    from omegaconf import DictConfig, ListConfig

    if isinstance(got, (DictConfig, ListConfig)):
        got = OmegaConf.to_container(got, resolve=True)
    if isinstance(expected, dict):
        for k, v in expected.items():
            assert isinstance(got, dict) and k in got, f"{where}.{k} missing"
            _expect(v, got[k], f"{where}.{k}")
    elif not (isinstance(expected, str) and "${" in expected):
        got = list(got) if isinstance(got, tuple) else got
        assert got == expected, f"{where}: the class gets {got!r}, the option file sets {expected!r}"


#: every group whose options name a class (``_target_``), the scheme's sub-groups included
CLASS_GROUPS = ["regularizer", "kernel", "time", "output", "runtime", "neighbors", "objective",
                "scheme", "scheme/support", "scheme/projection", "scheme/hyperviscosity",
                "scheme/shifting", "scheme/reorder", "scheme/collision"]


#: the regularizer (21 options, 15 s), scheme (4 s), output and scheme sub-group (2-4 s each)
#: groups run in the slow tier: default tier under 3 min on the 2-core machine (tiering of
#: 2026-12-22)
SLOW_GROUPS = ("regularizer", "scheme", "output", "scheme/support", "scheme/projection",
               "scheme/hyperviscosity", "scheme/shifting")


def _first_accepted(override):
    """The composed config and run spec of ``override`` on the default scene, or on the first
    scene that accepts it (a free-surface scheme refuses a periodic scene before any work);
    the default scene's error if none does."""
    try:
        cfg = compose_cfg(override)
        return cfg, build_spec(cfg)[0]
    except ValueError as first:
        for scene in _options("scene"):
            try:
                cfg = compose_cfg([f"scene={scene}", *override])
                return cfg, build_spec(cfg)[0]
            except ValueError:
                continue
        raise first


@pytest.mark.parametrize("group", ["scene", *(pytest.param(g, marks=pytest.mark.slow)
                                              if g in SLOW_GROUPS else g
                                              for g in CLASS_GROUPS)])
def test_every_option_composes_and_validates(group):
    """Each option file composes and validates (the whole run is built, before any work), and
    every value it sets reaches its class's constructor unchanged: from the file to the
    object in a straight line, no copy on the way."""
    for option in _options(group):
        override = [f"{group}={option}"]
        if group.startswith("scheme/"):   # a sub-group of the default scene's scheme
            override = ["scheme=paper", *override]
        path = Path(CONF) / group / f"{option}.yaml"
        own = OmegaConf.to_container(OmegaConf.load(path) or OmegaConf.create({}))
        cfg, spec = _first_accepted(override)
        own.pop("defaults", None)
        if group == "scene":
            got = spec.scene_params
        else:
            node = _node(cfg, group)
            if "_target_" not in node:       # scheme/<part>=none: no component
                assert not own and not node, option
                continue
            got = _constructor_kwargs(node)
            assert node._target_ == OmegaConf.select(compose_cfg(override), group.replace("/", ".")
                                                     + "._target_")
        for key, value in own.items():
            _expect(value, got[key] if key in got else None, f"{group}={option}: {key}")


def _sweep_params(cfg):
    """Swept values per key: a choice list (``a,b,c``), or for an Optuna range
    (``tag(log, interval(lo, hi))``) its lower bound."""
    params = cfg.hydra.sweeper.params
    out = {}
    for k, v in (params or {}).items():
        rng = re.search(r"interval\(\s*([^,\s]+)\s*,", str(v))
        out[k] = [rng.group(1)] if rng else str(v).split(",")
    return out


@pytest.mark.parametrize("group", [pytest.param("experiment", marks=pytest.mark.slow),
                                   pytest.param("sweep", marks=pytest.mark.slow), "launcher",
                                   pytest.param("debug", marks=pytest.mark.slow)])
# experiment 19 s, sweep 3.7 s, debug 3.0 s: in the slow tier (default tier under 3 min)
def test_overlays_compose(group):
    """Experiments and sweeps: every swept regularizer is an option of the group, and the first
    point of the sweep composes, validates and carries each swept value into the spec;
    experiments select their scene. Launchers select their plugin and set the Taichi thread
    count (the one exported to the job, where exported). debug=tiny is a few hundred
    particles and a few steps."""
    regs = set(_options("regularizer"))
    for option in _options(group):
        if group == "launcher" and option == "ray":
            try:  # only this option needs the ray plugin: the launchers after it still run
                import hydra_plugins.hydra_ray_launcher  # noqa: F401
            except ImportError:
                continue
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
            cfg1 = compose_cfg([f"{group}={option}", *first])
            spec, rt = build_spec(cfg1)
            for k, v in params.items():
                if "." in k:   # a key: its value reaches the scene or its group's class
                    g, _, key = k.partition(".")
                    got = (spec.scene_params[key] if g == "scene"
                           else _constructor_kwargs(_node(cfg1, g))[key])
                    assert float(got) == float(v[0]), (option, k, got)
                else:          # a group choice: the node is that option's (an empty
                    # option, such as scheme/integrator=euler, has no _target_ on either side)
                    want = _node(compose_cfg([f"{k}={v[0]}"]), k)
                    assert _node(cfg1, k).get("_target_") == want.get("_target_"), (option, k)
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


#: all in the slow tier (the golden cases run each scene at debug=tiny in the default tier)
@pytest.mark.slow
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
    want = compose_cfg([f"regularizer={reg}"]).regularizer._target_
    assert result["config"]["regularizer"]["_target_"] == want
    assert len(m) == len(ref) and np.allclose(m["t"], ref["t"])
    cols = [c for c in ref.columns if c.startswith(("err_", "linf"))]
    if not cols:  # no exact solution (the cavity): its reference comparison, finite and bounded
        own = [c for c in ref.columns if c.startswith("ghia_")]
        assert own, scene
        for c in own:
            assert np.all(np.isfinite(m[c])) and m[c].max() < 1.0, (reg, c)
        return
    if len(m) > 1:  # dynamic scenes: p = 0 before the first solve (err_p = 1 at t = 0)
        ref, m = ref[ref["t"] > 0], m[m["t"] > 0]
    if "err_lap_vx" not in cols:  # no exact velocity gradient (the free-surface scenes): their
        for c in cols:            # own references, where they are defined (the front's range)
            defined = ref[c].notna().to_numpy()
            assert defined.any(), (scene, c)
            for frame, who in ((ref, "none"), (m, reg)):
                v = frame[c].to_numpy()[defined]
                assert np.all(np.isfinite(v)) and np.abs(v).max() < err_max, (who, c, v)
        return
    assert "err_grad_vx" in cols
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
        reg = re.search(r"regularizer=(\w+)", overrides).group(1)
        labels.add(reg)
        assert res["config"]["regularizer"]["_target_"] == \
            compose_cfg([f"regularizer={reg}"]).regularizer._target_
    assert labels == {"none", "adaptive"}


@pytest.mark.parametrize("override,key", [
    ("regularizer.lam=-1", "regularizer.lam"),
    ("scene.dx=abc", "scene.dx"),
    ("scene.nxx=3", "nxx"),
    ("kernel=gauss", "kernel"),
    ("runtime.arch=tpu", "runtime.arch"),
    ("scheme.projection.solver=direct", "solver"),  # the approximate PPE: bicgstab | amg
    ("scheme.projection.shift=0.03", "shift"),      # ... it takes no shift
    ("scheme.projection.divergence=gmls", "divergence"),  # ... its divergence: sph1 | sph2
    ("regularizer=base_regularizer", "regularizer"),  # no such option (it ran as none)
])
def test_bad_override_names_the_key_and_writes_nothing(tmp_path, override, key):
    args = [override, f"hydra.run.dir={tmp_path}/run"]
    if override.startswith("regularizer.lam"):
        args.insert(0, "regularizer=fixed")
    if override.startswith("scheme.projection."):  # the approximate projection's PPE
        args.insert(0, "scheme=paper")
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


def test_the_whole_config_is_checked_before_taichi_starts():
    """The schemas are made from the classes (so their modules, and Taichi, are imported), but
    composing and validating a whole run never initialises Taichi: a bad config costs no
    start-up and no compilation."""
    code = ("import sys; sys.path.insert(0, 'tests'); from helpers import compose_cfg; "
            "from taichi_sph2.config.build import build_spec; from taichi_sph2 import runtime; "
            "from taichi_sph2.scenes.base import scene_classes; "
            "build_spec(compose_cfg(['debug=tiny'])); "
            "print(len(scene_classes()), runtime.is_initialized())")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True,
                         cwd=ROOT)
    n, initialised = out.stdout.split()[-2:]
    assert int(n) >= 3 and initialised == "False"


def _effects(overrides):
    from taichi_sph2.simulation.runner import _setup

    spec, _ = build_spec(compose_cfg(overrides))
    return spec, spec.scheme.pipeline(_setup(spec))


def test_orthogonal_projection_takes_its_options():
    """scheme/projection=orthogonal puts one orthogonal_projection where the PPE and its
    correction were, with the scene's rho and the options set on the command line; a key of
    another projection, or a value out of range, is refused naming it."""
    spec, effects = _effects(["scheme=paper", "scheme/projection=orthogonal",
                              "scheme.projection.solver=direct", "scheme.projection.shift=0.03"])
    names = [e.name for e in effects]
    assert names.count("orthogonal_projection") == 1
    assert "pressure_projection" not in names and "pressure_correction" not in names
    assert names.index("orthogonal_projection") < names.index("position_update")
    proj = effects[names.index("orthogonal_projection")]
    assert (proj.rho, proj.solver, proj.shift, proj.divergence) == (1.0, "direct", 0.03, "sph2")
    with pytest.raises(ValueError, match="shift"):
        build_spec(compose_cfg(["scheme/projection=orthogonal", "scheme.projection.shift=1.5"]))
    with pytest.raises(ValueError, match="amg"):   # the approximate PPE's key, not this one's
        build_spec(compose_cfg(["scheme/projection=orthogonal", "+scheme.projection.amg=rs"]))


def test_orthogonal_projection_takes_a_gmls_divergence():
    """scheme.projection.divergence=gmls with its degree and support reaches the effect; an
    out-of-range value is refused, naming its key and what it takes."""
    spec, effects = _effects(["scheme=paper", "scheme/projection=orthogonal",
                              "scheme.projection.divergence=gmls", "scheme.projection.gmls_order=3",
                              "scheme.projection.gmls_support=1.25"])
    proj = next(e for e in effects if e.name == "orthogonal_projection")
    assert (proj.divergence, proj.gmls_order, proj.gmls_support) == ("gmls", 3, 1.25)
    for bad, says in ((["scheme.projection.divergence=mls"], "one of ['sph2', 'gmls']"),
                      (["scheme.projection.gmls_order=9"], "1..6"),
                      (["scheme.projection.gmls_support=0.5"], ">= 1")):
        with pytest.raises(ValueError, match=re.escape(says)):
            build_spec(compose_cfg(["scheme/projection=orthogonal", *bad]))


@pytest.mark.slow   # default tier under 3 min on the 2-core machine (tiering of 2026-12-22)
def test_each_scene_chooses_its_scheme_and_the_command_line_wins():
    """scene=taylor_green (the default) runs scheme=accurate (the support frames, the
    orthogonal projection onto the GMLS divergence, the order-8 hyperviscosity), every other
    scene its own; a command-line scheme= overrides the scene's, and paper_tgv pins the
    paper's (docs/isph.md §1.4)."""
    own = {"taylor_green": "accurate", "taylor_green_shifted": "shifted", "cavity": "walls",
           "taylor_green_kinematic": "kinematic", "abc_flow": "paper",
           "abc_flow_kinematic": "kinematic", "static_disorder": "static",
           "elliptical_drop": "free_surface", "dam_break": "free_surface_impact"}
    assert set(own) == set(SCENES)
    for scene, scheme in own.items():
        assert compose_cfg([f"scene={scene}"]).scheme.label == scheme, scene
    spec, effects = _effects([])
    assert spec.scene == "taylor_green" and spec.scheme.support.name == "deformation"
    assert [e.name for e in effects] == ["layout", "viscosity", "hyperviscosity", "deformation",
                                         "orthogonal_projection", "position_update"]
    assert effects[4].divergence == "gmls" and effects[2].order == 8
    for ov in (["scheme=paper"], ["experiment=paper_tgv"], ["experiment=paper_tgv", "scheme=paper"]):
        spec, effects = _effects(ov)
        assert [e.name for e in effects] == ["layout", "viscosity", "pressure_projection",
                                             "pressure_correction", "position_update"], ov
    assert compose_cfg(["experiment=paper_tgv", "scheme=accurate"]).scheme.label == "accurate"


def test_a_scheme_that_does_not_fit_the_scene_is_refused_before_any_work():
    """The orthogonal projection has no wall rows: with the cavity's wall particles it is
    refused by the build, naming the way out (it failed at run time, after writing files)."""
    for ov in (["scene=cavity", "scheme=accurate"], ["scene=cavity", "scheme=paper",
                                                     "scheme/projection=orthogonal"]):
        with pytest.raises(ValueError, match="wall particles are not supported"):
            build_spec(compose_cfg(ov))
    with pytest.raises(ValueError, match="scheme=paper: an incompressible flow scheme"):
        build_spec(compose_cfg(["scene=static_disorder", "scheme=paper"]))
    with pytest.raises(ValueError, match="needs a flow"):
        build_spec(compose_cfg(["scene=static_disorder", "scheme/support=deformation"]))


def test_hyperviscosity_follows_the_viscous_predictor():
    """scheme/hyperviscosity=sph2 (sph2_8) puts one hyperviscosity effect right after the
    viscous predictor (before the support's deformation tracker and the projection), with its
    nu4 (nu8); bad values and both coefficients at once are refused, naming the key."""
    spec, effects = _effects(["scheme=paper", "scheme/hyperviscosity=sph2",
                              "scheme.hyperviscosity.nu4=3e-5", "scheme/support=deformation",
                              "scheme/projection=orthogonal"])
    names = [e.name for e in effects]
    assert names.count("hyperviscosity") == 1
    assert names.index("hyperviscosity") == names.index("viscosity") + 1
    assert names.index("hyperviscosity") < names.index("deformation")
    hv = effects[names.index("hyperviscosity")]
    assert (hv.nu, hv.order) == (3e-5, 4)
    assert "hyperviscosity" not in [e.name for e in _effects(["scene=cavity"])[1]]
    for bad, key in ((["scheme/hyperviscosity=sph2", "scheme.hyperviscosity.nu4=0"], "nu4"),
                     (["scheme/hyperviscosity=sph2_8", "scheme.hyperviscosity.nu8=-1"], "nu8"),
                     (["scheme/hyperviscosity=sph2", "scheme.hyperviscosity.nu8=1e-10"],
                      "not both")):
        with pytest.raises(ValueError, match=re.escape(key)):
            build_spec(compose_cfg(["scheme=paper", *bad]))
    with pytest.raises(ValueError, match=re.escape("no scheme/hyperviscosity option")):
        build_spec(compose_cfg(["scheme=paper", "+scheme.hyperviscosity.nu4=1e-5"]))
