"""Temporal convergence of the dynamic Taylor-Green run (issue #38): reads the sweep of
``experiment=time_order_tgv`` (or any runs of one scene at several dt, each with a snapshot at
the common end time) and prints, per time integration, ERR u at the end time and the
self-convergence of each particle's velocity and position between dt and dt/2.

    python -m taichi_sph2 experiment=time_order_tgv
    python benchmarks/time_order_tgv.py runs/time_order_tgv/<date> [--csv out.csv]

Self-convergence: ``d(dt) = max_i |u_i(dt) - u_i(dt/2)|`` over the same particle ``i`` (ids) in
the two runs at the end time, and the same for the positions (minimum image on the periodic
box); the observed order is ``log2(d(dt) / d(dt/2))`` between neighbouring dt. Unlike ERR u,
which carries the spatial error of the layout (a floor that no dt removes), the difference of
two runs on the same layout history measures the time integration alone. ERR u's own order is
``log(e1 / e2) / log(dt1 / dt2)``.
"""

import argparse
import json
from pathlib import Path

import numpy as np
import pandas as pd


def _runs(sweep: Path) -> list[dict]:
    out = []
    for d in sorted(p for p in sweep.iterdir() if (p / "result.json").exists()):
        r = json.loads((d / "result.json").read_text())
        cfg = r["config"]
        snaps = sorted((d / "snapshots").glob("t_*.npz"))
        m = pd.read_csv(d / "metrics.csv")
        target = (cfg["scheme"].get("integrator") or {}).get("_target_")   # module = option
        integ = target.split(".")[-2] if target else "euler"
        out.append({"dir": d, "status": r["status"], "integrator": integ,
                    "dt": float(r["info"]["dt"]), "t": float(m["t"].iloc[-1]),
                    "err_u": float(m["err_u"].iloc[-1]),
                    "err_grad_vx": float(m["err_grad_vx"].iloc[-1]),
                    "snap": np.load(snaps[-1]) if snaps else None,
                    "box": 2.0})   # the Taylor-Green box [-1, 1]^2
    return out


def _by_id(s):
    order = np.argsort(s["ids"])
    return s["x"][order], s["u"][order]


def table(sweep: Path) -> pd.DataFrame:
    rows = []
    runs = _runs(sweep)
    for integ in sorted({r["integrator"] for r in runs}):
        group = sorted((r for r in runs if r["integrator"] == integ), key=lambda r: -r["dt"])
        for k, r in enumerate(group):
            row = {"integrator": integ, "dt": r["dt"], "status": r["status"], "t": r["t"],
                   "err_u": r["err_u"], "err_grad_vx": r["err_grad_vx"]}
            if k + 1 < len(group) and r["snap"] is not None and group[k + 1]["snap"] is not None:
                x1, u1 = _by_id(r["snap"])
                x2, u2 = _by_id(group[k + 1]["snap"])
                dx = x1 - x2
                dx -= r["box"] * np.round(dx / r["box"])   # minimum image
                row["d_u"] = float(np.abs(u1 - u2).max())
                row["d_x"] = float(np.abs(dx).max())
            rows.append(row)
    df = pd.DataFrame(rows)
    for col, name in (("d_u", "order_u"), ("d_x", "order_x")):
        if col in df:   # d_k ~ C dt_k^p (1 - r^-p): with a constant ratio r, log(d_k/d_k+1)/log r
            df[name] = np.nan
            for integ, g in df.groupby("integrator"):
                v, dt = g[col].to_numpy(), g["dt"].to_numpy()
                df.loc[g.index[1:], name] = np.log(v[:-1] / v[1:]) / np.log(dt[:-1] / dt[1:])
    for integ, g in df.groupby("integrator"):
        e, dt = g["err_u"].to_numpy(), g["dt"].to_numpy()
        df.loc[g.index[1:], "order_err_u"] = np.log(e[:-1] / e[1:]) / np.log(dt[:-1] / dt[1:])
    return df


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("sweep", type=Path, help="the sweep directory (its numbered run folders)")
    ap.add_argument("--csv", type=Path, help="also write the table here")
    args = ap.parse_args(argv)
    df = table(args.sweep)
    print(df.to_markdown(index=False, floatfmt=".3g"))
    if args.csv:
        df.to_csv(args.csv, index=False)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
