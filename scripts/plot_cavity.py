"""Centre-line velocities of cavity runs against Ghia, Ghia & Shin (1982) (docs/walls.md §5).

    python scripts/plot_cavity.py OUT.png RUN_DIR[=LABEL] [RUN_DIR[=LABEL] ...] [RESULTS.npz=LABEL]
    python scripts/plot_cavity.py --kappa OUT.png SNAPSHOT.npz     # kappa(M) of every particle

Each run directory holds ``centerline_u.csv``, ``centerline_v.csv`` and ``result.json`` (its
``info.ghia`` gives Re and the RMS); Ghia's points are those of the run's Re. A
``results.npz`` is PySPH's ``pysph run cavity`` output (its centre lines ``u_c(x)``,
``v_c(x)`` on 101 points, averaged over its last outputs), drawn at the Re of the run before it;
its RMS against Ghia is computed here the same way as the package's (linear interpolation of
the line at Ghia's points) and printed. A snapshot
(``snapshots/t_*.npz``) gives the kappa(M) map, wall particles marked.
"""

import json
import os
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from taichi_sph2.analytic.ghia import compare, tables  # noqa: E402


def main(out, runs):
    fig, (au, av) = plt.subplots(1, 2, figsize=(10, 4.4))
    seen, re = set(), None
    for spec in runs:
        path, _, label = spec.partition("=")
        d = Path(path)
        if d.suffix == ".npz":   # PySPH's results.npz, at the Re of the run before it
            if re is None:
                sys.exit(f"{d}: a PySPH results.npz must follow a run directory (its Re)")
            z = np.load(d)
            ref = {k: (tables()[k][0], tables()[k][1][re]) for k in ("u", "v")}
            g = compare(ref, lambda s: np.interp(s, z["x"], z["u_c"]),
                        lambda s: np.interp(s, z["x"], z["v_c"]))
            print(f"{d}: Re {re}: " + ", ".join(f"{k} {v:.4f}" for k, v in g.items()))
            name = f"{label or d.name} (RMS {g['ghia_rms']:.4f})"
            au.plot(z["u_c"], z["x"], "--", label=name)
            av.plot(z["x"], z["v_c"], "--", label=name)
            continue
        g = json.loads((d / "result.json").read_text())["info"]["ghia"]
        re = int(round(g["re"]))
        cu = np.loadtxt(d / "centerline_u.csv", delimiter=",", skiprows=1)
        cv = np.loadtxt(d / "centerline_v.csv", delimiter=",", skiprows=1)
        name = f"{label or d.name} (RMS {g.get('ghia_rms', float('nan')):.4f})"
        au.plot(cu[:, 1], cu[:, 0], label=name)
        av.plot(cv[:, 0], cv[:, 1], label=name)
        if re not in seen and re in tables()["u"][1]:
            seen.add(re)
            (yu, tu), (xv, tv) = ((tables()[k][0], tables()[k][1][re]) for k in ("u", "v"))
            au.plot(tu, yu, "ko", mfc="none", label=f"Ghia et al. 1982, Re = {re}")
            av.plot(xv, tv, "ko", mfc="none", label=f"Ghia et al. 1982, Re = {re}")
    au.set(xlabel="u / U", ylabel="y / L", title="u along x = L/2")
    av.set(xlabel="x / L", ylabel="v / U", title="v along y = L/2")
    for a in (au, av):
        a.grid(alpha=0.3)
        a.legend(fontsize=7)
    _save(fig, out)


def kappa(out, snapshot):
    z = np.load(snapshot)
    x, c, wall = z["x"], z["cond"], z["kind"] != 0
    fig, ax = plt.subplots(figsize=(5.6, 4.8))
    sc = ax.scatter(x[:, 0], x[:, 1], c=np.log10(c), s=6, cmap="viridis", vmin=0.5, vmax=2.0)
    ax.scatter(x[wall, 0], x[wall, 1], s=14, facecolors="none", edgecolors="k", linewidths=0.3)
    fig.colorbar(sc, label="log10 kappa(M_i)")
    ax.set(aspect="equal", title=f"kappa(M), t = {float(z['t']):.2f} s (walls circled); fluid max "
           f"{c[~wall].max():.1f}", xlabel="x / L", ylabel="y / L")
    _save(fig, out, dpi=80)


def _save(fig, out, dpi=120):
    fig.tight_layout()
    out = Path(out)
    tmp = out.with_name(f".{out.name}.{os.getpid()}.tmp.png")
    fig.savefig(tmp, dpi=dpi)  # atomic: complete or absent
    os.replace(tmp, out)


if __name__ == "__main__":
    if len(sys.argv) < 3:
        sys.exit(__doc__)
    if sys.argv[1] == "--kappa":
        kappa(sys.argv[2], sys.argv[3])
    else:
        main(sys.argv[1], sys.argv[2:])
