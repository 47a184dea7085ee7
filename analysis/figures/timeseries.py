"""Fig. 3 (ERR_grad v_x top, ERR_lap v_x bottom against t, one panel per regularizer, with the
per-particle percentile envelope) and Fig. 4 (per-component Hessian errors against t)."""

from analysis.style import colour, plt


def error_timeseries(metrics, labels: list[str], runs=None):
    fig, axes = plt.subplots(2, len(labels), figsize=(3.2 * len(labels), 5.2), squeeze=False,
                             sharex=True)
    for col, label in enumerate(labels):
        m = metrics[metrics["label"] == label].sort_values("t")
        for row, (l2, pre) in enumerate((("err_grad_vx", "e_grad_vx"), ("err_lap_vx", "e_lap_vx"))):
            ax = axes[row][col]
            if m.empty:
                ax.set_title(f"{label}: no data")
                continue
            c = colour(label, m["lam"].iloc[0])
            ax.fill_between(m["t"], m[f"{pre}_p50"], m[f"{pre}_p99"], color=c, alpha=0.2,
                            label="particles p50-p99")
            ax.semilogy(m["t"], m[f"{pre}_linf"], color=c, lw=0.6, ls=":", label="particles max")
            ax.semilogy(m["t"], m[l2], color=c, lw=1.5, label="relative L2")
            status = m["status"].iloc[0]
            ax.set_title(label + ("" if status == "ok" else f" ({status})"))
            if col == 0:
                ax.set_ylabel("ERR grad v_x" if row == 0 else "ERR lap v_x")
            if row == 1:
                ax.set_xlabel("t [s]")
    axes[0][0].legend(loc="upper left")
    fig.tight_layout()
    return fig


def component_errors(metrics, labels: list[str]):
    fig, axes = plt.subplots(1, len(labels), figsize=(3.2 * len(labels), 2.8), squeeze=False,
                             sharey=True)
    for ax, label in zip(axes[0], labels):
        m = metrics[metrics["label"] == label].sort_values("t")
        for comp, ls in (("xx", "-"), ("yy", "--"), ("2xy", ":")):
            if f"err_x_{comp}" in m:
                ax.semilogy(m["t"], m[f"err_x_{comp}"], ls=ls, color=colour(label, m["lam"].iloc[0] if len(m) else None),
                            label=f"x_{comp}")
        ax.set_title(label)
        ax.set_xlabel("t [s]")
    axes[0][0].set_ylabel("relative L2 error of x")
    axes[0][0].legend()
    fig.tight_layout()
    return fig


def n_series(fig) -> int:
    """Number of plotted line series (tests use it to check a figure is non-trivial)."""
    return sum(len(ax.get_lines()) for ax in fig.axes)

