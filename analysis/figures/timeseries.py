"""Fig. 3 (ERR_grad v_x top, ERR_lap v_x bottom against t, one panel per regularizer, with the
per-particle percentile envelope) and Fig. 4 (per-component Hessian errors against t).

Panels wrap at :data:`MAX_COLS` per row; every curve stops at its run's breakdown (see
:func:`clip_breakdown`), so one diverged run does not stretch the shared y scale to 1e27."""

import math

import numpy as np

from ..style import colour, plt

#: panels per row at most (12 regularizers in one row were 5000 px wide)
MAX_COLS = 4
#: relative error above which an operator carries no information (the run has broken down)
BREAKDOWN = 1.0

ERROR_ROWS = (("err_grad_vx", "e_grad_vx", "ERR grad v_x"), ("err_lap_vx", "e_lap_vx", "ERR lap v_x"))


def clip_breakdown(m, error: str, ceiling: float = BREAKDOWN):
    """Rows of one run (sorted by t) up to the last one before ``error`` first exceeds ``ceiling``
    or is not finite, and not past the run's ``t_fail`` when it did not end ok."""
    m = m.sort_values("t")
    if "t_fail" in m and "status" in m and len(m) and m["status"].iloc[0] != "ok":
        tf = float(m["t_fail"].iloc[0]) if m["t_fail"].notna().iloc[0] else math.inf
        m = m[m["t"] <= tf + 1e-12]
    if error not in m:
        return m
    e = m[error].to_numpy(float)
    bad = np.flatnonzero(~np.isfinite(e) | (e > ceiling))
    return m.iloc[: bad[0]] if len(bad) else m


def _grid(n_panels: int, blocks: int, height: float, ncols: int = MAX_COLS):
    """``blocks`` stacked blocks of ``n_panels`` panels, at most ``ncols`` per row, y shared
    within a block; returns the figure and, per block, its ``n_panels`` axes."""
    nc = max(1, min(ncols, n_panels))
    nr = math.ceil(n_panels / nc) if n_panels else 1
    fig, axes = plt.subplots(blocks * nr, nc, figsize=(3.2 * nc, height * blocks * nr),
                             squeeze=False, sharex=True)
    out = []
    for b in range(blocks):
        flat = list(axes[b * nr:(b + 1) * nr].flat)
        for ax in flat[1:]:
            ax.sharey(flat[0])
        for ax in flat[n_panels:]:
            ax.set_visible(False)
        for ax in flat:
            ax.xaxis.set_tick_params(labelbottom=True)
        out.append(flat[:n_panels])
    return fig, out


def error_timeseries(metrics, labels: list[str], runs=None):
    """One panel per series (``labels``, matched on ``series`` when present, else ``label``)."""
    key = "series" if "series" in metrics else "label"
    fig, blocks = _grid(len(labels), 2, 2.6)
    for col, label in enumerate(labels):
        m = metrics[metrics[key] == label].sort_values("t")
        for row, (l2, pre, name) in enumerate(ERROR_ROWS):
            ax = blocks[row][col]
            if m.empty:
                ax.set_title(f"{label}: no data", fontsize=8)
                continue
            c = colour(str(m["label"].iloc[0]), m["lam"].iloc[0])
            mc = clip_breakdown(m, l2)
            ax.fill_between(mc["t"], mc[f"{pre}_p50"], mc[f"{pre}_p99"], color=c, alpha=0.2,
                            label="particles p50-p99")
            ax.semilogy(mc["t"], mc[f"{pre}_linf"], color=c, lw=0.6, ls=":", label="particles max")
            ax.semilogy(mc["t"], mc[l2], color=c, lw=1.5, label="relative L2")
            status = m["status"].iloc[0]
            cut = ("" if len(mc) == len(m) else f", cut at t={mc['t'].max():.3g}" if len(mc)
                   else f", all > {BREAKDOWN:g}")
            ax.set_title(label + ("" if status == "ok" else f" ({status})") + cut, fontsize=8)
            if col % MAX_COLS == 0:
                ax.set_ylabel(name)
            ax.set_xlabel("t [s]")
    blocks[0][0].legend(loc="upper left")
    fig.tight_layout()
    return fig


def component_errors(metrics, labels: list[str]):
    key = "series" if "series" in metrics else "label"
    fig, (axes,) = _grid(len(labels), 1, 2.8)
    for col, (ax, label) in enumerate(zip(axes, labels)):
        m = metrics[metrics[key] == label].sort_values("t")
        c = colour(str(m["label"].iloc[0]), m["lam"].iloc[0]) if len(m) else "#7f7f7f"
        for comp, ls in (("xx", "-"), ("yy", "--"), ("2xy", ":")):
            if f"err_x_{comp}" in m:
                mc = clip_breakdown(m, f"err_x_{comp}")
                ax.semilogy(mc["t"], mc[f"err_x_{comp}"], ls=ls, color=c, label=f"x_{comp}")
        status = m["status"].iloc[0] if len(m) else "no data"
        ax.set_title(label + ("" if status == "ok" else f" ({status})"), fontsize=8)
        ax.set_xlabel("t [s]")
        if col % MAX_COLS == 0:
            ax.set_ylabel("relative L2 error of x")
    axes[0].legend()
    fig.tight_layout()
    return fig


def n_series(fig) -> int:
    """Number of plotted line series (tests use it to check a figure is non-trivial)."""
    return sum(len(ax.get_lines()) for ax in fig.axes)
