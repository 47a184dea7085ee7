"""The oracle study (issue #9): per case and output time, the best fixed lambda chosen
afterwards from a sweep, and the ratio of every regularizer's error to it.

A *case* is everything but the regularizer (scene, dx, h/dx, k, eps, seed ...): runs are
grouped by their overrides with the regularizer ones removed. The oracle at time t is
``min over fixed-lambda runs of the case`` of the error at t; a ratio <= 1 beats it.
"""

import re

import numpy as np
import pandas as pd

REG_OVERRIDE = re.compile(r"(^|\s)regularizer(\.[\w]+)?=\S+")


def case_key(overrides: str) -> str:
    rest = REG_OVERRIDE.sub(" ", overrides or "").split()
    return " ".join(sorted(rest)) or "default"


def oracle_table(runs: pd.DataFrame, summary: pd.DataFrame, error: str) -> pd.DataFrame:
    """Long table: case, t, label, series (the run), error, oracle, oracle_lam, ratio."""
    s = summary.dropna(subset=["t"]).merge(runs[["run_dir", "overrides"]], on="run_dir")
    s["case"] = s["overrides"].map(case_key)
    rows = []
    for (case, t), g in s.groupby(["case", "t"]):
        fixed = g[g["regularizer"] == "fixed"].dropna(subset=[error])
        if fixed.empty:
            continue
        best = fixed.loc[fixed[error].idxmin()]
        for _, r in g.iterrows():
            rows.append({"case": case, "t": t, "label": r["label"],
                         "series": r.get("series", r["label"]), "error": r[error],
                         "oracle": best[error], "oracle_lam": best["lam"],
                         "ratio": r[error] / best[error] if best[error] > 0 else np.nan})
    return pd.DataFrame(rows)


def worst_ratio(table: pd.DataFrame) -> pd.DataFrame:
    """Per label: the worst (max) ratio over every case and time, and where it happens."""
    if table.empty:
        return table
    idx = table.groupby("label")["ratio"].idxmax()
    out = table.loc[idx, ["label", "ratio", "case", "t"]].rename(columns={"ratio": "worst_ratio"})
    out["median_ratio"] = out["label"].map(table.groupby("label")["ratio"].median())
    return out.sort_values("worst_ratio").reset_index(drop=True)
