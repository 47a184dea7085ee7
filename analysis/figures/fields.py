"""The paper's Figs. 1-2: particles coloured by lambda_i, and by the per-particle grad v_x
error, side by side for two runs on a shared log colour scale."""

from pathlib import Path

import numpy as np
from matplotlib.colors import LogNorm

from analysis.style import plt


def load_snapshot(run_dir: str, t: float):
    snaps = sorted((Path(run_dir) / "snapshots").glob("t_*.npz"))
    if not snaps:
        return None
    times = np.array([float(p.stem[2:]) for p in snaps])
    k = int(np.argmin(np.abs(times - t)))
    if abs(times[k] - t) > 1e-6:
        return None
    return dict(np.load(snaps[k]))


def particle_maps(panels: list[tuple[str, dict]], key: str, title: str, floor: float = 1e-8):
    """One panel per (label, snapshot) with ``key`` on a shared LogNorm; zeros shown at floor."""
    vals = [np.maximum(np.asarray(s[key], float), floor) for _, s in panels]
    vmin = max(min(v.min() for v in vals), floor)
    vmax = max(max(v.max() for v in vals), vmin * 10)
    fig, axes = plt.subplots(1, len(panels), figsize=(4.2 * len(panels), 3.8), squeeze=False)
    sc = None
    for ax, (label, snap), v in zip(axes[0], panels, vals):
        x = snap["x"]
        sc = ax.scatter(x[:, 0], x[:, 1], c=v, s=6, cmap="viridis", norm=LogNorm(vmin, vmax))
        ax.set_aspect("equal")
        ax.set_title(f"{label}, t = {float(snap['t']):.2f} s")
        ax.set_xlabel("x")
        ax.set_ylabel("y")
    fig.colorbar(sc, ax=axes[0].tolist(), shrink=0.85, label=title)
    return fig
