"""Accuracy per wall-second of the dynamic Taylor-Green run, this package against PySPH, side
by side in one run, at our t = 1 s and 2 s (issues #17, #28; BENCHMARKS.md §12).

    python3 -m venv /tmp/peer-venv && /tmp/peer-venv/bin/pip install 'numpy<2' cython mako pytools &&
        /tmp/peer-venv/bin/pip install pysph==1.0b2 h5py matplotlib scipy mpi4py mpich
    python benchmarks/pareto_tgv.py --pysph /tmp/peer-venv/bin/pysph [--out runs/bench_pareto]
        [--nx 40 80 160] [--only ours|pysph] [--points 0 2 6] [--max-n 1600]
    python benchmarks/pareto_tgv.py --from-csv OUT/pareto.csv [MORE.csv ...]   # redraw / merge

The matched case of benchmarks/pysph_side_by_side.py (PySPH's unit box with ``--re 2000`` is
ours at half the time: PySPH t = 0.5 / 1 is our t = 1 / 2 s). Points, one at a time, each code at
its best settings on this machine:

* ours, the default thread count (``runtime.cpu_max_num_threads=null``: Taichi's, one per core):
  the Taylor-Green scene's default scheme (``scheme=accurate``: deformation support, orthogonal
  projection with the GMLS divergence, order-8 hyperviscosity) at dx = 0.1 to 2 s and at
  dx = 0.05, 0.025 to 1 s (at dx = 0.05 it breaks down at 1.33 s: no 2 s point); the same with
  the order-4 hyperviscosity (``scheme/hyperviscosity=sph2``) at dx = 0.05 to 2 s; the package's
  shifted scheme (``scene=taylor_green_shifted``: the paper's scheme with PS-A shifting) at
  dx = 0.1, 0.05, 0.025 to 2 s;
* PySPH 1.0b2 with OpenMP on 2 threads: ``edac``, ``isph`` and ``isph --shift-freq 1`` (its
  particle shifting) at each ``--nx``, to PySPH t = 1 (our 2 s), each with its own time step.

Error: the PySPH-compatible ``l1`` of the speed (docs/metrics.md §8) at our t = 1 s and 2 s (none
past a run's end; an l1 above 1 is a blown-up run); cost: loop wall seconds (PySPH's "Run took",
ours without the compiling first step) per simulated second of our time, over the time the run
covered. Writes ``OUT/pareto.csv`` after every point and ``OUT/pareto.png`` (the analysis
package's :func:`analysis.figures.cost.codes_pareto`), and prints a markdown table with the load
averages and, for each PySPH point, the cheapest non-shifting run of ours that dominates it.
"""

import argparse
import os
import platform
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
sys.path.insert(0, str(Path(__file__).resolve().parent))
from analysis.tables import pareto_front  # noqa: E402
from pysph_runner import run_taylor_green  # noqa: E402
from tgv_time_step import run_ours  # noqa: E402

TIMES = (1.0, 2.0)  # [s] our time; PySPH's is half
#: ours: label -> (N, overrides, t_end [s], shifting)
ACC, HV4, SHIFT = ["scheme=accurate"], ["scheme=accurate", "scheme/hyperviscosity=sph2"], \
    ["scene=taylor_green_shifted"]
#: (regularizer=none unless the overrides name one; --points picks some by index, default all)
ADAPT = ACC + ["regularizer=adaptive"]
OURS = {"accurate (order-8 hv), dx = 0.1": (400, ACC + ["scene.dx=0.1"], 2.0, False),
        "accurate (order-8 hv), dx = 0.05": (1600, ACC + ["scene.dx=0.05"], 1.0, False),
        "accurate (order-8 hv) + adaptive, dx = 0.05": (1600, ADAPT + ["scene.dx=0.05"], 2.0, False),
        "accurate (order-8 hv), dx = 0.025": (6400, ACC + ["scene.dx=0.025"], 1.0, False),
        "accurate + order-4 hv, dx = 0.05": (1600, HV4 + ["scene.dx=0.05"], 2.0, False),
        "shifted (paper + PS-A), dx = 0.1": (400, SHIFT + ["scene.dx=0.1"], 2.0, True),
        "shifted (paper + PS-A), dx = 0.05": (1600, SHIFT + ["scene.dx=0.05"], 2.0, True),
        "shifted (paper + PS-A), dx = 0.025": (6400, SHIFT + ["scene.dx=0.025"], 2.0, True)}
#: PySPH: label -> (scheme, extra options, shifting)
PYSPH = {"edac": ("edac", [], False), "isph": ("isph", [], False),
         "isph + shifting": ("isph", ["--shift-freq", "1"], True)}


def _status_at(row: dict, t_reached: float) -> None:
    """Per time: ``ok`` where the run reached it, else why not."""
    for T in TIMES:
        if np.isfinite(row.get(f"l1_{T:g}", np.nan)):
            row[f"status_{T:g}"] = "ok"
        elif str(row["status"]).startswith("blown up") or row["status"] not in ("ok",):
            row[f"status_{T:g}"] = f"{row['status']} (t = {t_reached:.3g} s)"
        else:
            row[f"status_{T:g}"] = f"not run (ends at {t_reached:g} s)"


def pysph(exe, label, nx, out: Path) -> dict:
    scheme, extra, shifting = PYSPH[label]
    load = os.getloadavg()[0]
    run = run_taylor_green(exe, scheme, nx, TIMES[-1] / 2, out / f"pysph_{label.replace(' + ', '_')}_{nx}",
                           openmp=True, pfreq=20, extra=extra)
    row = {"code": "PySPH 1.0b2", "variant": f"{label}, nx = {nx}", "N": nx * nx, "shifting": shifting,
           "threads": 2, "t_end": TIMES[-1], "load": load, "load_end": os.getloadavg()[0],
           "command": f"pysph run taylor_green --scheme {scheme} --nx {nx} --re 2000 --tf {TIMES[-1] / 2:g} "
                      f"--pfreq 20 --openmp {' '.join(extra)}".strip()}
    t_reached = np.nan
    if run.results is not None:
        t = 2 * np.asarray(run.results["t"])
        t_reached = float(t[-1])
        for T in TIMES:  # linear between its outputs (every 20 steps); none past its end
            ok = t[-1] >= T * (1 - 1e-6)
            row[f"l1_{T:g}"] = float(np.interp(T, t, run.results["l1"])) if ok else np.nan
    row["t_reached"] = t_reached
    row["cost_s_per_s"] = run.loop_s / (t_reached if np.isfinite(t_reached) and run.returncode == 0
                                        else TIMES[-1])
    row["status"] = "ok" if run.returncode == 0 and run.results is not None else f"rc {run.returncode}"
    if run.returncode != 0:
        row["error"] = " ".join(run.output.split()[-40:])
        if "too many cells" in row["error"]:   # its particles flew apart
            row["status"] = "blown up"
    row = _blown_up(row)
    _status_at(row, t_reached)
    return row


def _blown_up(row: dict) -> dict:
    """An l1 above 1 (the speed error larger than the speed) is a blown-up run: no point."""
    for T in TIMES:
        if row.get(f"l1_{T:g}", 0) > 1:
            row[f"l1_{T:g}"] = np.nan
            if not str(row["status"]).startswith("blown up"):
                row["status"] = f"blown up by {T:g} s"
    return row


def ours(name, spec, out: Path, k: int) -> dict:
    n, extra, t_end, shifting = spec
    load = os.getloadavg()[0]
    reg = [] if any(o.startswith("regularizer=") for o in extra) else ["regularizer=none"]
    overrides = [f"scene.t_end={t_end}", *reg, "output.snapshots=false", *extra]
    # threads "null": Taichi's default (one per core), the package's own default
    res, m, cost = run_ours(out / f"ours_{k}", overrides, threads="null")
    row = {"code": "taichi_sph2", "variant": name, "N": n, "shifting": shifting, "threads": "default (2)",
           "t_end": t_end, "load": load, "load_end": os.getloadavg()[0], "cost_s_per_s": cost,
           "status": res["status"] + (f" at {res['info']['t_fail']:g} s" if "t_fail" in res["info"] else ""),
           "command": "python -m taichi_sph2 " + " ".join(overrides)}
    t_reached = float(m["t"].iloc[-1])
    row["t_reached"] = t_reached
    for T in TIMES:  # linear between metrics rows (a CFL step need not land on T)
        ok = t_reached >= T * (1 - 1e-6)
        row[f"l1_{T:g}"] = float(np.interp(T, m["t"], m["l1"])) if ok else np.nan
        row[f"err_u_{T:g}"] = float(np.interp(T, m["t"], m["err_u"])) if ok else np.nan
    row = _blown_up(row)
    _status_at(row, t_reached)
    return row


def figure(df: pd.DataFrame, path: Path) -> None:
    """The analysis package's code-against-code Pareto figure, written atomically; shifting runs
    drawn as codes of their own."""
    from analysis.figures.cost import codes_pareto

    df = df.copy()
    df["code"] = [c + (" + shifting" if bool(s) else "") for c, s in zip(df["code"], df["shifting"])]
    fig, _ = codes_pareto(df.reset_index(drop=True), [f"l1_{T:g}" for T in TIMES],
                          [f"t = {T:g} s (ours)" for T in TIMES], ylabel="l1 (speed)")
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp.png")
    fig.savefig(tmp, dpi=110)
    os.replace(tmp, path)


def write_csv(df: pd.DataFrame, out: Path) -> None:
    tmp = out / ".pareto.csv.tmp"
    df.to_csv(tmp, index=False)
    os.replace(tmp, out / "pareto.csv")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--pysph", help="the pysph executable of a PySPH 1.0b2 venv")
    ap.add_argument("--out", default="runs/bench_pareto")
    ap.add_argument("--nx", type=int, nargs="+", default=[40, 80, 160])
    ap.add_argument("--only", choices=["ours", "pysph"], help="run only one code's points")
    ap.add_argument("--max-n", type=int, default=None,
                    help="leave out our points with more particles (their runs take longest)")
    ap.add_argument("--pysph-schemes", nargs="+", choices=list(PYSPH), default=list(PYSPH),
                    help="run only these PySPH variants")
    ap.add_argument("--points", nargs="+", type=int, default=None,
                    help="run only these of our points (0-based, in the order of OURS)")
    ap.add_argument("--from-csv", nargs="+", help="redraw (and merge) finished pareto.csv files")
    a = ap.parse_args(argv)
    if not (a.pysph or a.from_csv or a.only == "ours"):
        ap.error("--pysph PATH is needed (or --from-csv to redraw a finished run)")
    if a.from_csv:
        out = Path(a.from_csv[0]).parent if len(a.from_csv) == 1 else Path(a.out)
        out.mkdir(parents=True, exist_ok=True)
        df = pd.concat([pd.read_csv(f) for f in a.from_csv], ignore_index=True)
        df = pd.DataFrame([_blown_up(r) for r in df.to_dict("records")])
    else:
        out = Path(a.out) / time.strftime("%Y-%m-%d_%H-%M-%S")
        out.mkdir(parents=True)
        rows = []
        if a.only != "pysph":
            for k, (n, e) in enumerate(OURS.items()):
                if (a.max_n is not None and e[0] > a.max_n) or \
                        (a.points is not None and k not in a.points):
                    continue
                rows.append(ours(n, e, out, k))
                write_csv(pd.DataFrame(rows), out)
        if a.only != "ours":
            for nx in a.nx:
                for label in a.pysph_schemes:
                    rows.append(pysph(a.pysph, label, nx, out))
                    write_csv(pd.DataFrame(rows), out)
        df = pd.DataFrame(rows)
    write_csv(df, out)
    figure(df, out / "pareto.png")
    print(f"# {time.strftime('%Y-%m-%d %H:%M')} on {platform.node()} ({platform.machine()}, "
          f"{os.cpu_count()} cores), one point at a time; ours at the default thread count, "
          f"PySPH with OpenMP on 2 threads; {out}\n")
    heads = " | ".join(f"l1 at {T:g} s | status at {T:g} s" for T in TIMES)
    print(f"| code | variant | N | {heads} | t reached [s] | loop s per simulated s | "
          f"on the front ({' / '.join(f'{T:g} s' for T in TIMES)}) | load avg (start / end) |")
    print("|---|---|---|" + "---|---|" * len(TIMES) + "---|---|---|---|")
    fr = {T: pareto_front(df["cost_s_per_s"], df[f"l1_{T:g}"]) for T in TIMES}
    for i, r in df.iterrows():
        cells = " | ".join(f"{r[f'l1_{T:g}']:.3g} | {r[f'status_{T:g}']}" for T in TIMES)
        front = " / ".join("yes" if fr[T][i] else "no" for T in TIMES)
        print(f"| {r['code']} | {r['variant']} | {r['N']} | {cells} | {r['t_reached']:.3g} | "
              f"{r['cost_s_per_s']:.3g} | {front} | {r['load']:.2f} / {r['load_end']:.2f} |")
    print("\n| t | PySPH point | dominated by (non-shifting runs of ours) | if not: by how much |"
          "\n|---|---|---|---|")
    for T in TIMES:
        for line in domination(df, T):
            print(line)
    return 0


def domination(df: pd.DataFrame, T: float) -> list[str]:
    """For each PySPH point with an error at ``T``: the cheapest non-shifting point of ours that
    has both a lower error and a lower cost, or, if none has, our most accurate non-shifting
    point that is cheaper (its error over the peer's) and our cheapest non-shifting point that is
    more accurate (its cost over the peer's)."""
    e, c = f"l1_{T:g}", "cost_s_per_s"
    us = df[(df["code"] == "taichi_sph2") & ~df["shifting"].astype(bool) & np.isfinite(df[e])
            & np.isfinite(df[c])]
    lines = []
    for _, r in df[(df["code"] != "taichi_sph2") & np.isfinite(df[e])].iterrows():
        head = f"| {T:g} s | {r['variant']} ({r[c]:.3g} s/s, {r[e]:.3g}) |"
        dom = us[(us[e] < r[e]) & (us[c] < r[c])]
        if len(dom):
            b = dom.sort_values(c).iloc[0]
            lines.append(f"{head} {b['variant']}, N = {b['N']} ({b[c]:.3g} s/s, {b[e]:.3g}) | – |")
            continue
        cheaper, better = us[us[c] < r[c]], us[us[e] < r[e]]
        how = []
        if len(cheaper):
            b = cheaper.sort_values(e).iloc[0]
            how.append(f"our most accurate cheaper point ({b['variant']}) has {b[e] / r[e]:.3g}x "
                       "its error")
        if len(better):
            b = better.sort_values(c).iloc[0]
            how.append(f"our cheapest more accurate point ({b['variant']}) costs "
                       f"{b[c] / r[c]:.3g}x")
        lines.append(f"{head} none | {'; '.join(how) or 'no point of ours is cheaper or more accurate'} |")
    return lines


if __name__ == "__main__":
    raise SystemExit(main())
