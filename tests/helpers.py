"""Compose the package's Hydra config and run a job in-process (tests only)."""

import json
from pathlib import Path

import pandas as pd
from hydra import compose, initialize_config_dir

CONF = str(Path(__file__).resolve().parents[1] / "conf")


def compose_cfg(overrides=()):
    from taichi_sph2.config.schema import register

    register()
    with initialize_config_dir(version_base="1.3", config_dir=CONF):
        return compose("config", overrides=list(overrides))


def run_job(tmp_path, overrides=()):
    from taichi_sph2.config.build import build_run

    cfg = compose_cfg(overrides)
    out = Path(tmp_path)
    build_run(cfg, out).execute()
    result = json.loads((out / "result.json").read_text())
    metrics = pd.read_csv(out / "metrics.csv") if (out / "metrics.csv").exists() else None
    return result, metrics
