"""The paper's Figs. 1-2: particles coloured by lambda_i, and by the per-particle grad v_x
error, side by side for two runs on a shared log colour scale."""

import logging
from pathlib import Path

import numpy as np
from matplotlib.colors import LogNorm

from ..style import plt

log = logging.getLogger("analysis")


def snapshot_times(run_dir) -> dict[float, Path]:
    """Output time -> snapshot file (``snapshots/t_<time>.npz``)."""
    out = {}
    for p in sorted((Path(run_dir) / "snapshots").glob("t_*.npz")):
        try:
            out[round(float(p.stem[2:]), 9)] = p
        except ValueError:
            log.warning("%s: not a snapshot name (t_<time>.npz), skipped", p)
    return out


def load_snapshot(run_dir: str, t: float, times=None):
    """The snapshot nearest to ``t`` (among ``times`` when given) as a dict, or None when the
    run has none or it cannot be read (one warning naming the file)."""
    snaps = snapshot_times(run_dir)
    if times is not None:
        snaps = {k: v for k, v in snaps.items() if k in set(times)}
    if not snaps:
        return None
    k = min(snaps, key=lambda tk: (abs(tk - t), tk))
    try:
        with np.load(snaps[k]) as z:
            return dict(z)
    except Exception as exc:  # noqa: BLE001 -- a damaged snapshot only drops its figure
        log.warning("skipped damaged snapshot %s: %s: %s", snaps[k], type(exc).__name__, exc)
        return None


def particle_maps(panels: list[tuple[str, dict]], key: str, title: str, floor: float = 1e-8,
                  suptitle: str | None = None):
    """One panel per (label, snapshot) with ``key`` on a shared LogNorm; zeros shown at floor."""
    vals = [np.maximum(np.asarray(s[key], float), floor) for _, s in panels]
    vmin = max(min(v.min() for v in vals), floor)
    vmax = max(max(v.max() for v in vals), vmin * 10)
    fig, axes = plt.subplots(1, len(panels), figsize=(4.2 * len(panels), 3.8), squeeze=False,
                             layout="constrained")
    sc = None
    for ax, (label, snap), v in zip(axes[0], panels, vals):
        x = snap["x"]
        sc = ax.scatter(x[:, 0], x[:, 1], c=v, s=6, cmap="viridis", norm=LogNorm(vmin, vmax))
        ax.set_aspect("equal")
        ax.set_title(f"{label}, t = {float(snap['t']):.4g} s")
        ax.set_xlabel("x")
        ax.set_ylabel("y")
    fig.colorbar(sc, ax=axes[0].tolist(), shrink=0.85, label=title)
    if suptitle:
        fig.suptitle(suptitle, fontsize=9)
    return fig
