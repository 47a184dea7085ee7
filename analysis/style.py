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


def colour(label: str, lam=None) -> str:
    if label.startswith("fixed"):
        import numpy as np

        lv = np.log10(lam) if lam and lam > 0 else -4
        return FIXED_CMAP(0.35 + 0.6 * (lv + 6) / 5)
    base = label.split("(")[0]
    return BASE_COLOURS.get(base, BASE_COLOURS.get(base.split("_")[0], "#7f7f7f"))


def apply() -> None:
    plt.rcParams.update({
        "figure.dpi": 110, "savefig.dpi": 130, "font.size": 9, "axes.grid": True,
        "grid.alpha": 0.3, "legend.fontsize": 7, "axes.titlesize": 9,
    })
