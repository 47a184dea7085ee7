"""Accuracy against cost (one point per run, Pareto front marked), the same for several codes
side by side at several times, and convergence (error against dx, log-log, with O(dx) and
O(dx^2) guides)."""

import numpy as np

from ..style import colour, line, plt, short_log_ticks
from ..tables import pareto_front


COST_LABELS = {"wall_per_step_s": "wall seconds per step",
               "wall_per_sim_s": "wall seconds per simulated second (wall per step / dt)"}


def accuracy_vs_cost(points, error: str, cost: str = "wall_per_step_s"):
    """``points``: one row per run with ``label``, ``lam``, ``status``, ``cost`` and ``error``.
    Returns the figure and the Pareto mask aligned with ``points`` (False where no cost)."""
    fig, ax = plt.subplots(figsize=(5.2, 3.8))
    has = points[cost].notna().to_numpy()
    p = points[has]
    front = pareto_front(p[cost], p[error])
    name = "series" if "series" in p else "label"
    for (_, r), on in zip(p.iterrows(), front):
        ok = r["status"] == "ok"
        ax.loglog(r[cost], r[error] if np.isfinite(r[error]) else np.nan, ls="none",
                  marker=line(r["label"])["marker"] if ok else "x", ms=9 if on else 6,
                  mec="k" if on else None, color=colour(r["label"], r.get("lam")), label=r[name])
    if "dx" in p and p["dx"].nunique() > 1:  # resolution is a cost knob too: label the points
        for _, r in p.iterrows():
            if np.isfinite(r[error]):
                ax.annotate(f"{r['dx']:g}", (r[cost], r[error]), fontsize=5, xytext=(3, 2),
                            textcoords="offset points")
    fp = p[front].sort_values(cost)
    ax.loglog(fp[cost], fp[error], "k--", lw=0.8, label="Pareto front")
    from matplotlib.ticker import NullFormatter

    ax.xaxis.set_minor_formatter(NullFormatter())  # minor log labels overlapped
    ax.set_xlabel(COST_LABELS.get(cost, cost))
    ax.set_ylabel(error)
    short_log_ticks(ax.xaxis)
    short_log_ticks(ax.yaxis)
    handles, labels = ax.get_legend_handles_labels()
    uniq = dict(zip(labels, handles))
    ax.legend(uniq.values(), uniq.keys(), fontsize=6, ncol=2)
    fig.tight_layout()
    full = np.zeros(len(points), bool)
    full[has] = front
    return fig, full


def codes_pareto(df, errors: list[str], titles: list[str], cost: str = "cost_s_per_s",
                 codes=None, ylabel: str | None = None):
    """One panel per error column: every row of ``df`` (``code``, ``variant``, ``cost`` and
    the error columns) a point, marker by code, numbered, with the key of numbers to code and
    variant beside the panels, and the Pareto front over all codes dashed
    (benchmarks/pareto_tgv.py). Returns the figure and the front mask of each panel (aligned
    with ``df``)."""
    codes = list(dict.fromkeys(df["code"])) if codes is None else codes
    fig, axes = plt.subplots(1, len(errors), figsize=(4.6 * len(errors) + 3.6, 4.4),
                             squeeze=False)
    number = {i: k + 1 for k, i in enumerate(df.index)}
    fronts = []
    for ax, err, title in zip(axes[0], errors, titles):
        e = df[err]
        front = pareto_front(df[cost], e)
        fronts.append(np.asarray(front))
        for code, mk in zip(codes, "os^vD"):
            sel = df["code"] == code
            ax.scatter(df.loc[sel, cost], e[sel], marker=mk, label=code)
            for i, r in df[sel & np.isfinite(e)].iterrows():
                ax.annotate(str(number[i]), (r[cost], r[err]), fontsize=7,
                            xytext=(3, 2), textcoords="offset points")
        f = df[front].sort_values(cost)
        ax.plot(f[cost], f[err], "k--", lw=0.8, label="Pareto front")
        ax.set(xscale="log", yscale="log", xlabel="loop wall s per simulated s",
               ylabel=ylabel or err,
               title=title)
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=7)
    key = "\n".join(f"{number[i]:>2}  {r['code']}: {r['variant']}" for i, r in df.iterrows())
    fig.tight_layout(rect=(0, 0, 1 - 3.6 / fig.get_figwidth(), 1))
    fig.text(1 - 3.5 / fig.get_figwidth(), 0.5, key, fontsize=6, va="center", family="monospace")
    return fig, fronts


def convergence(df, x: str, errors: list[str], by: str = "label"):
    fig, ax = plt.subplots(figsize=(5.2, 3.8))
    for err, ls in zip(errors, ("-", "--", ":", "-.")):
        for key, g in df.dropna(subset=[err]).groupby(by):
            g = g.sort_values(x)
            ax.loglog(g[x], g[err], ls, marker=line(str(key))["marker"], color=colour(str(key)),
                      label=f"{key}: {err}")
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
