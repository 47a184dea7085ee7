"""One matplotlib style and a fixed colour per regularizer, so every figure reads the same."""

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

BASE_COLOURS = {
    # adaptive (default rule kalman) and kalman are the same method: the same colour
    "none": "#000000", "adaptive_paper": "#d62728", "adaptive": "#9467bd", "kalman": "#9467bd",
    "tsvd": "#8c564b",
    "det_blend": "#e377c2", "evidence": "#17becf", "gcv": "#bcbd22",
    "conditioning": "#2ca02c", "conditioning_tau0.25": "#98df8a",
    "adaptive_operator_prior": "#ff9896", "kalman_ungated": "#c5b0d5",
    "evidence_pooled": "#ff7f0e",
}
FIXED_CMAP = plt.get_cmap("Blues")

#: (line style, marker) per regularizer, so labels of one colour (adaptive and kalman by design)
#: or of look-alike colours (kalman and kalman_ungated) still read apart on one axes.
LINES = {
    "none": ("-", "o"), "adaptive_paper": ("-", "s"), "adaptive": ("--", "D"),
    "kalman": ("-", "^"), "kalman_ungated": (":", "v"), "tsvd": ("-.", "P"),
    "det_blend": ("--", "X"), "evidence": ("-", "h"), "evidence_pooled": ("--", "H"),
    "gcv": ("-.", "*"), "conditioning": ("-", "<"), "conditioning_tau0.25": ("--", ">"),
    "adaptive_operator_prior": (":", "d"), "fixed": ("-", "p"),
}


def line(label: str) -> dict:
    """``ls`` and ``marker`` keyword arguments of a label (its base name before ``(`` / ``[``)."""
    base = label.split("(")[0].split(" [")[0]
    if base.startswith("fixed"):
        base = "fixed"
    ls, marker = LINES.get(base, LINES.get(base.split("_")[0], ("-", "o")))
    return {"ls": ls, "marker": marker}


def colour(label: str, lam=None) -> str:
    if label.startswith("fixed"):
        import numpy as np

        lv = np.log10(lam) if lam and lam > 0 else -4
        return FIXED_CMAP(0.35 + 0.6 * (lv + 6) / 5)
    base = label.split("(")[0].split(" [")[0]
    return BASE_COLOURS.get(base, BASE_COLOURS.get(base.split("_")[0], "#7f7f7f"))


def apply() -> None:
    plt.rcParams.update({
        "figure.dpi": 110, "savefig.dpi": 130, "font.size": 9, "axes.grid": True,
        "grid.alpha": 0.3, "legend.fontsize": 7, "axes.titlesize": 9,
    })


def short_log_ticks(axis) -> None:
    """Three significant digits on a log axis spanning under a decade (its minor labels were
    printed as 5.96241e-02); call it after plotting. Wider axes keep matplotlib's labels."""
    import warnings

    import numpy as np
    from matplotlib.ticker import FuncFormatter

    with warnings.catch_warnings():  # an axis with no positive data warns here
        warnings.simplefilter("ignore", UserWarning)
        lo, hi = sorted(axis.get_view_interval())
    if not (lo > 0 and np.log10(hi / lo) < 1):
        return
    fmt = FuncFormatter(lambda v, _: f"{v:.3g}")
    axis.set_major_formatter(fmt)
    axis.set_minor_formatter(fmt)
