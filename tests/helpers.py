"""Compose the package's Hydra config and run a job in-process (tests only).

``SPH2_TEST_NUDGE=1e-12`` (an environment variable, for scripts/machine_variants.py): every
config composed here gets ``scene.perturb`` of that many spacings (unless the test sets its
own), so the whole suite runs on initial layouts nudged by a seeded jitter far below any
physical scale: the goldens and the tests' bounds must hold for it as they hold on another
machine (tests/tolerances.py)."""

import json
import os
from pathlib import Path
from unittest import mock

import pandas as pd
from hydra import compose, initialize_config_dir

CONF = str(Path(__file__).resolve().parents[1] / "conf")


def compose_cfg(overrides=(), hydra=False):
    """The composed config; ``hydra=True`` keeps the ``hydra`` node (launcher, sweeper)."""
    from taichi_sph2.config.schema import register

    register()
    overrides = list(overrides) + nudge_overrides(overrides)
    with initialize_config_dir(version_base="1.3", config_dir=CONF):
        return compose("config", overrides=overrides, return_hydra_config=hydra)


def nudge() -> float:
    """The ``SPH2_TEST_NUDGE`` of this process, in spacings (0: none)."""
    return float(os.environ.get("SPH2_TEST_NUDGE", "0") or 0)


def nudge_overrides(overrides=()) -> list[str]:
    """``["scene.perturb=<nudge>"]`` under ``SPH2_TEST_NUDGE`` unless the overrides set it."""
    if not nudge() or any(str(o).startswith("scene.perturb=") for o in overrides):
        return []
    return [f"scene.perturb={nudge():.17g}"]


def run_job(tmp_path, overrides=()):
    """Build and execute one job in this process. Where the job's runtime settings equal the
    active ones (the session's CPU/f64 runtime), Taichi is not re-initialised: a re-init drops
    every compiled kernel and costs ~0.6 s per job. Jobs run through the CLI (subprocess tests)
    keep the real ``ti.init``."""
    from taichi_sph2 import runtime
    from taichi_sph2.job import build_run

    cfg = compose_cfg(overrides)
    out = Path(tmp_path)
    job = build_run(cfg, out)
    active = runtime._state["config"]
    if active is not None and job.runtime_cfg == active:
        with mock.patch.object(runtime, "init", lambda *a, **k: active):
            job.execute()
    else:
        job.execute()
    result = json.loads((out / "result.json").read_text())
    metrics = pd.read_csv(out / "metrics.csv") if (out / "metrics.csv").exists() else None
    return result, metrics
