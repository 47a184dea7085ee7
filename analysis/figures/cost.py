"""Accuracy against cost (one point per run, Pareto front marked) and convergence (error
against dx, log-log, with O(dx) and O(dx^2) guides)."""

import numpy as np

from analysis.style import colour, plt
from analysis.tables import pareto_front


def accuracy_vs_cost(points, error: str, cost: str = "wall_per_step_s"):
    """``points``: one row per run with ``label``, ``lam``, ``status``, ``cost`` and ``error``."""
    fig, ax = plt.subplots(figsize=(5.2, 3.8))
    p = points.dropna(subset=[cost])
    front = pareto_front(p[cost], p[error])
    for (_, r), on in zip(p.iterrows(), front):
        marker = "o" if r["status"] == "ok" else "x"
        ax.loglog(r[cost], r[error] if np.isfinite(r[error]) else np.nan, marker, ms=9 if on else 6,
                  mec="k" if on else None, color=colour(r["label"], r.get("lam")), label=r["label"])
    if "dx" in p and p["dx"].nunique() > 1:  # resolution is a cost knob too: label the points
        for _, r in p.iterrows():
            if np.isfinite(r[error]):
                ax.annotate(f"{r['dx']:g}", (r[cost], r[error]), fontsize=5, xytext=(3, 2),
                            textcoords="offset points")
    fp = p[front].sort_values(cost)
    ax.loglog(fp[cost], fp[error], "k--", lw=0.8, label="Pareto front")
    from matplotlib.ticker import NullFormatter

    ax.xaxis.set_minor_formatter(NullFormatter())  # minor log labels overlapped
    ax.set_xlabel("wall seconds per step" if cost == "wall_per_step_s" else cost)
    ax.set_ylabel(error)
    handles, labels = ax.get_legend_handles_labels()
    uniq = dict(zip(labels, handles))
    ax.legend(uniq.values(), uniq.keys(), fontsize=6, ncol=2)
    fig.tight_layout()
    return fig, front


def convergence(df, x: str, errors: list[str], by: str = "label"):
    fig, ax = plt.subplots(figsize=(5.2, 3.8))
    for err, ls in zip(errors, ("-", "--", ":", "-.")):
        for key, g in df.dropna(subset=[err]).groupby(by):
            g = g.sort_values(x)
            ax.loglog(g[x], g[err], ls, marker="o", color=colour(str(key)), label=f"{key}: {err}")
    xs = np.sort(df[x].dropna().unique())
    if len(xs) >= 2:
        ref = df[errors[0]].dropna()
        y0 = float(ref.max()) if len(ref) else 1.0
        ax.loglog(xs, y0 * (xs / xs.max()), "k:", lw=0.8, label="O(dx)")
        ax.loglog(xs, y0 * (xs / xs.max()) ** 2, "k-.", lw=0.8, label="O(dx^2)")
        ax.set_xticks(xs)
        ax.set_xticklabels([f"{v:.3g}" for v in xs])
    ax.set_xlabel(x)
    ax.set_ylabel("relative L2 error")
    ax.legend(fontsize=6)
    fig.tight_layout()
    return fig
