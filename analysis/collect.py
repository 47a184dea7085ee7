"""Find every run below some directories (any nesting, any launcher) and load it as tidy
pandas tables: one row per run (labels from the resolved config and the overrides) and one
row per run x metrics sample."""

import json
from pathlib import Path

import numpy as np
import pandas as pd
import yaml

LABEL_KEYS = {
    "regularizer": ("regularizer", "name"), "rule": ("regularizer", "rule"),
    "lam": ("regularizer", "lam"),
    "scene": ("scene", "name"), "dx": ("scene", "dx"), "n": ("scene", "n"),
    "eps": ("scene", "eps"), "kernel": ("kernel", "name"), "h_over_dx": ("kernel", "h_over_dx"),
    "dt": ("time", "dt"), "study": ("study",),
}


#: runs written before an option existed, by the key their config lacks (not even null):
#: ``adaptive`` without ``rule`` was the paper's lambda, ``kalman`` without ``tau`` the
#: ungated filter (issue #9); they are labelled by their present names.
LEGACY = {"adaptive": ("rule", "adaptive_paper"), "kalman": ("tau", "kalman_ungated")}


def find_runs(paths) -> list[Path]:
    """Directories holding a ``result.json``, ``metrics.csv`` or ``.hydra/`` (incomplete runs)."""
    found = set()
    for p in map(Path, paths):
        if not p.exists():
            raise FileNotFoundError(f"{p} does not exist")
        for marker in ("result.json", "metrics.csv", ".hydra/config.yaml"):
            for f in p.rglob(marker):
                run = f.parent if marker != ".hydra/config.yaml" else f.parent.parent
                if ".submitit" not in run.parts:
                    found.add(run)
    return sorted(found)


def _get(cfg, path):
    for k in path:
        if not isinstance(cfg, dict) or k not in cfg:
            return None
        cfg = cfg[k]
    return cfg


def label_of(regularizer, lam, overrides=(), legacy=None) -> str:
    """``fixed(lam=1e-04)`` for the fixed ridge; otherwise the regularizer group option chosen
    on the command line (``conditioning_tau0.25``) or the name, plus any ``regularizer.key=v``
    overrides, e.g. ``adaptive_paper(kappa_lambda=3)``.

    ``legacy``: the present name of a run written before an option existed (see
    :data:`LEGACY`), which replaces the group option it was run with."""
    if regularizer == "fixed" and lam is not None and not pd.isna(lam):
        return f"fixed(lam={lam:.0e})"
    choice = legacy or str(regularizer)
    extra = []
    for ov in overrides or ():
        key, _, val = ov.lstrip("+~").partition("=")
        if key == "regularizer" and val:
            choice = legacy if (legacy and val == regularizer) else val
        elif key.startswith("regularizer."):
            extra.append(f"{key.split('.', 1)[1]}={val}")
    return choice + (f"({', '.join(extra)})" if extra else "")


def load_run(run: Path) -> tuple[dict, pd.DataFrame | None]:
    res_path, hydra_cfg = run / "result.json", run / ".hydra" / "config.yaml"
    result = json.loads(res_path.read_text()) if res_path.exists() else None
    if result is not None:
        cfg = result.get("config", {})
    elif hydra_cfg.exists():
        cfg = yaml.safe_load(hydra_cfg.read_text()) or {}
    else:
        cfg = {}
    overrides = []
    ov = run / ".hydra" / "overrides.yaml"
    if ov.exists():
        overrides = yaml.safe_load(ov.read_text()) or []
    info = (result or {}).get("info", {})
    row = {"run_dir": str(run), "run_id": run.name, "overrides": " ".join(overrides)}
    for k, path in LABEL_KEYS.items():
        row[k] = _get(cfg, path)
    row["status"] = (result or {}).get("status", "incomplete")
    row["t_fail"] = info.get("t_fail", info.get("t_stop"))
    row["reason"] = info.get("reason")
    row["n_particles"] = info.get("n_particles")
    row["n_steps"] = info.get("n_steps")
    row["wall_s"] = (result or {}).get("wall_s")
    row["wall_loop_s"] = info.get("wall_loop_s")
    for name, w in (info.get("wall_per_effect_s") or {}).items():
        row[f"wall_{name}_s"] = w
    legacy = None
    reg_cfg = cfg.get("regularizer") or {}
    if row["regularizer"] in LEGACY and LEGACY[row["regularizer"]][0] not in reg_cfg:
        legacy = LEGACY[row["regularizer"]][1]
        if row["regularizer"] == "adaptive":
            row["rule"] = "paper"
    row["label"] = label_of(row["regularizer"], row["lam"], overrides, legacy=legacy)
    metrics = None
    if (run / "metrics.csv").exists():
        try:
            metrics = pd.read_csv(run / "metrics.csv")
        except pd.errors.EmptyDataError:
            metrics = None
    if metrics is not None and len(metrics):
        last = metrics.iloc[-1]
        row["t_last"] = float(last["t"])
        steps = max(int(last["step"]), 1)
        row["wall_first_step_s"] = float(last.get("wall_first_step_s", np.nan))
        total = float(last.get("wall_total_s", np.nan))
        row["wall_per_step_s"] = (total - row["wall_first_step_s"]) / steps if steps > 0 else np.nan
        if row["n_particles"]:
            row["us_per_particle_step"] = 1e6 * row["wall_per_step_s"] / row["n_particles"]
    return row, metrics


def collect(paths) -> tuple[pd.DataFrame, pd.DataFrame]:
    """``(runs, metrics)``: one row per run; one row per run x sample, labels joined in."""
    rows, frames = [], []
    for run in find_runs(paths):
        row, m = load_run(run)
        rows.append(row)
        if m is not None:
            m = m.copy()
            m.insert(0, "run_dir", row["run_dir"])
            frames.append(m)
    runs = pd.DataFrame(rows)
    if runs.empty:
        return runs, pd.DataFrame()
    metrics = pd.concat(frames, ignore_index=True) if frames else pd.DataFrame(columns=["run_dir"])
    labels = ["run_dir", "label", "regularizer", "lam", "scene", "dx", "n", "eps", "kernel",
              "h_over_dx", "status"]
    metrics = metrics.merge(runs[labels], on="run_dir", how="left")
    return runs, metrics
