"""``python -m analysis report RUN_OR_SWEEP_DIR... [-o OUT]``: tables (CSV), figures (PNG) and
``report.md`` / ``report.html`` with one sentence under each saying what it shows.

Every figure and table is produced from the collected run directories only. Diverged,
interrupted and incomplete runs appear with their status; they never stop the report.
"""

import base64
import logging
import math
import os
import re
import tempfile
from pathlib import Path

import numpy as np
import pandas as pd

from . import style, tables
from .collect import collect
from .figures.cost import accuracy_vs_cost, convergence
from .figures.fields import load_snapshot, particle_maps, snapshot_times
from .figures.surface import surface_maps
from .figures.timeseries import BREAKDOWN, component_errors, error_timeseries

log = logging.getLogger("analysis")
#: columns of report.md's run summary (the full err_summary is linked as CSV)
SUMMARY_ERRORS = ("err_u", "err_grad_vx", "err_lap_vx", "err_grad_p")   # err_u: the README's headline
#: tables wider than this are linked from report.md, not shown
MD_MAX_COLS = 12


def _order_labels(labels):
    def key(label):
        if label.split(" [")[0] == "none":
            return (0, 0.0, label)
        if label.startswith("fixed"):
            lam = re.search(r"lam=([^,)\]]+)", label)
            try:
                return (1, float(lam.group(1)), label)
            except (AttributeError, ValueError):
                return (1, math.inf, label)
        return (2, 0.0, label)

    return sorted(set(labels), key=key)


def build_report(paths, out_dir, t_fields: float = 0.29, t_cost: float | None = None,
                 error: str = "err_grad_vx") -> dict:
    """Collect, write every table and figure, and return what was written."""
    style.apply()
    out = Path(out_dir)
    missing = [str(p) for p in paths if not Path(p).is_dir()]
    if missing:   # before anything is written (no report folder below a path that is not there)
        raise SystemExit(f"error: no such run or sweep directory: {', '.join(missing)}")
    runs, metrics = collect(paths)
    if runs.empty:
        raise SystemExit(f"error: no runs found below {', '.join(map(str, paths))} "
                         "(looked for result.json, metrics.csv or .hydra/)")
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise SystemExit(f"error: cannot write the report folder {out}: "
                         f"{exc.strerror or exc}") from None
    written: dict = {"tables": {}, "figures": {}, "notes": {}, "skipped": []}
    summary = tables.err_summary(runs, metrics)
    _csv(tables.readable_summary(summary, SUMMARY_ERRORS), out / "summary.csv", written, "summary",
         "One row per run: status, t_fail, ERR u and the relative L2 errors and median lambda at the "
         "scene's last common output time t (the last one every ok run reached).")
    _csv(summary, out / "err_summary.csv", written, "err_summary",
         "Every run at every output time: errors, percentiles, lambda and kappa statistics.")
    for err in tables.ERRORS:
        piv = tables.err_table(summary, err)
        if not piv.empty and piv.drop(columns=["status", "t_fail"]).notna().any().any():
            _csv(piv.reset_index(), out / f"err_table_{err}.csv", written, f"err_table_{err}",
                 f"Relative L2 {err} per regularizer (rows) at the paper's output times.")
    _csv(tables.cost(runs), out / "cost.csv", written, "cost",
         "Particles, steps, wall seconds in total, per step and per effect, first step "
         "(includes compilation).")
    kin = tables.kinematic_table(summary)
    if not kin.empty:
        _csv(kin.reset_index(), out / "kinematic_table.csv", written, "kinematic_table",
             "Kinematic TGV (docs/metrics.md): SPH(1)/SPH(2) gradient and Laplacian errors "
             "and max kappa(M) at t = 0.2, 0.29, 0.4, 0.5.")
    if len(metrics):
        labels = _order_labels(metrics["series"].dropna())
        for scene, ms in metrics.groupby("scene"):
            if ms["t"].nunique() < 2:
                written["skipped"].append(f"fig3/fig4 {scene}: one output time only")
                continue
            if "err_grad_vx" not in ms or ms["err_grad_vx"].isna().all():
                written["skipped"].append(f"fig3/fig4 {scene}: no operator errors (the scene "
                                          "has no exact velocity gradient)")
                continue
            lab = [l for l in labels if l in set(ms["series"])]
            fig = error_timeseries(ms, lab)
            _png(fig, out / f"fig3_errors_{scene}.png", written, f"fig3_{scene}",
                 f"{scene}: ERR grad v_x (upper block) and ERR lap v_x (lower block) against "
                 "time, one panel per regularizer, y shared within a block; the band is the "
                 "50-99 % range of per-particle errors. Each curve stops at the last sample "
                 f"before its relative L2 error exceeds {BREAKDOWN:g} (breakdown) or at the run's "
                 "t_fail; a cut panel says where.")
            fig = component_errors(ms, lab)
            _png(fig, out / f"fig4_components_{scene}.png", written, f"fig4_{scene}",
                 f"{scene}: relative error of each Hessian component x = (u_xx, u_yy, 2u_xy), "
                 f"each curve stopped before it exceeds {BREAKDOWN:g}.")
        _field_figures(runs, out, t_fields, written)
        _cost_figure(runs, summary, out, t_cost, error, written)
        _convergence(runs, summary, out, written)
        _free_surface(runs, metrics, out, written)
    _oracle(runs, summary, out, written)
    _markdown(runs, out, written)
    return written


def _atomic(path: Path, write) -> None:
    """``write(tmp_path)`` into a temporary file of the same folder, then rename it over ``path``."""
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=path.suffix)
    os.close(fd)
    umask = os.umask(0)
    os.umask(umask)
    try:
        os.chmod(tmp, 0o666 & ~umask)  # mkstemp makes it private; a report is not
        write(tmp)
        os.replace(tmp, path)
    except BaseException:
        os.unlink(tmp)
        raise


def _oracle(runs, summary, out, written):
    from .oracle import oracle_table, worst_ratio

    for err in ("err_grad_vx", "err_lap_vx"):
        if err not in summary:   # scenes without an exact velocity gradient
            continue
        tab = oracle_table(runs, summary, err)
        if tab.empty or tab["label"].nunique() < 2:
            continue
        _csv(tab, out / f"oracle_{err}.csv", written, f"oracle_{err}",
             f"Ratio of every regularizer's {err} to the best fixed lambda chosen afterwards "
             "(the oracle), per case and output time.")
        _csv(worst_ratio(tab), out / f"oracle_worst_{err}.csv", written, f"oracle_worst_{err}",
             f"Worst and median ratio to the oracle over all cases and times ({err}).")
        fig, ax = style.plt.subplots(figsize=(6, 3.6))
        for label, g in tab.groupby("label"):
            if label.startswith("fixed"):
                continue
            g = g.sort_values("t")
            for k, (_, gc) in enumerate(g.groupby(["case", "series"])):  # one line per run
                gc = gc[gc["error"] <= BREAKDOWN]  # past breakdown the ratio means nothing
                ax.semilogy(gc["t"], gc["ratio"], **style.line(label), ms=4,
                            color=style.colour(label), label=label if k == 0 else None, lw=1)
        ax.axhline(1.0, color="k", lw=0.8)
        ax.axhline(1.2 if "lap" in err else 1.1, color="k", ls="--", lw=0.8, label="goal")
        ax.set_xlabel("t [s]")
        ax.set_ylabel(f"{err} / oracle")
        style.short_log_ticks(ax.yaxis)
        ax.legend(fontsize=6, ncol=2)
        fig.tight_layout()
        _png(fig, out / f"fig7_oracle_{err}.png", written, f"fig7_oracle_{err}",
             f"Ratio of {err} to the per-time best fixed lambda (1 = oracle, dashed = goal); "
             f"samples past breakdown ({err} > {BREAKDOWN:g}) are not drawn (they are in the CSV).")


def _csv(df, path, written, key, note):
    """Written without the index (tables that have a meaningful one reset it first)."""
    _atomic(path, lambda tmp: df.to_csv(tmp, index=False))
    written["tables"][key] = path
    written["notes"][key] = note


def _png(fig, path, written, key, note):
    _atomic(path, lambda tmp: fig.savefig(tmp, format="png"))
    style.plt.close(fig)
    written["figures"][key] = path
    written["notes"][key] = note


def _field_figures(runs, out, t, written):
    """Figs. 1-2 at the output time nearest to ``t`` that both runs have (each its nearest where
    they share none): ``none`` and the paper's rule, or the first other regularizer."""
    for scene, rs in runs.groupby("scene"):
        have = set(rs["label"])
        paper = next((lb for lb in ("adaptive_paper", "adaptive(rule=paper)") if lb in have), None)
        rest = [lb for lb in _order_labels(have) if lb != "none"]
        other = paper or next((lb for lb in rest if not lb.startswith("fixed")), None) or next(
            iter(rest), None)
        if "none" not in have or other is None:
            written["skipped"].append(f"fig1/fig2 {scene}: needs a run of none and of another "
                                      "regularizer")
            continue
        picks = []
        for label in ("none", other):
            cand = rs[rs["label"] == label].sort_values("status", key=lambda s: s != "ok")
            run_dir = next((d for d in cand["run_dir"] if snapshot_times(d)), None)
            if run_dir is not None:
                picks.append((label, run_dir))
        if len(picks) < 2:
            written["skipped"].append(f"fig1/fig2 {scene}: no snapshots in the none and {other} runs")
            continue
        common = set(snapshot_times(picks[0][1])) & set(snapshot_times(picks[1][1]))
        panels = [(lb, load_snapshot(d, t, times=common or None)) for lb, d in picks]
        if any(snap is None for _, snap in panels):
            written["skipped"].append(f"fig1/fig2 {scene}: a snapshot could not be read")
            continue
        used = sorted({round(float(snap["t"]), 6) for _, snap in panels})
        at = " and ".join(f"{u:g}" for u in used)
        when = f"t = {at} s" + ("" if used == [round(t, 6)] else f" (nearest output to the "
                                                                   f"requested {t:g} s)")
        side = "the paper's adaptive rule" if paper else other
        _png(particle_maps(panels, "lam", "lambda_i", suptitle=f"{scene}: lambda_i at {when}"),
             out / f"fig1_lambda_{scene}.png", written, f"fig1_{scene}",
             f"{scene}: particles coloured by lambda_i at {when} (none left, {side} right, "
             "shared log scale; lambda = 0 shown at the floor).")
        if any("e_grad" not in snap for _, snap in panels):
            written["skipped"].append(f"fig2 {scene}: no per-particle gradient errors")
            continue
        _png(particle_maps(panels, "e_grad", "|grad v_x error| / (U k F)",
                           suptitle=f"{scene}: grad v_x error at {when}"),
             out / f"fig2_grad_error_{scene}.png", written, f"fig2_{scene}",
             f"{scene}: per-particle grad v_x error at {when} (none left, {side} right), "
             "shared log scale.")


def _free_surface(runs, metrics, out, written):
    """The free-surface table and, per scene, kappa(M_i) and lambda_i of the surface layer at
    the last snapshot every run with snapshots reached (docs/free_surface.md §6)."""
    fs = tables.free_surface(runs, metrics)
    if fs.empty:
        return
    _csv(fs, out / "free_surface.csv", written, "free_surface",
         "Free-surface runs: status, the last row's errors (the drop's semi-major axis and "
         "velocity; the dam break's front at the last time inside the experiment's range), the "
         "surface layer over the run (most surface particles, largest kappa(M) and median "
         "lambda there; rows where some surface kappa is infinite) and the wall time.")
    for scene, rs in runs[runs["run_dir"].isin(set(metrics.dropna(subset=["n_surface"])
                                                   ["run_dir"]))].groupby("scene"):
        picks = [(lb, d) for lb, d in zip(rs["series"], rs["run_dir"]) if snapshot_times(d)]
        if not picks:
            written["skipped"].append(f"surface maps {scene}: no snapshots")
            continue
        common = set.intersection(*(set(snapshot_times(d)) for _, d in picks))
        t = max(common) if common else None
        panels = [(lb, load_snapshot(d, t if t is not None else math.inf,
                                     times=common or None)) for lb, d in _order_pairs(picks)]
        panels = [(lb, s) for lb, s in panels if s is not None and "surface" in s]
        if not panels:
            written["skipped"].append(f"surface maps {scene}: no readable snapshot")
            continue
        _png(surface_maps(panels, suptitle=f"{scene}: the surface layer"),
             out / f"surface_maps_{scene}.png", written, f"surface_maps_{scene}",
             f"{scene}: kappa(M_i) (upper row) and lambda_i (lower row) of the free-surface "
             "particles at the last snapshot all runs reached, one column per run; the "
             "interior in grey.")


def _order_pairs(pairs):
    order = {lb: i for i, lb in enumerate(_order_labels([lb for lb, _ in pairs]))}
    return sorted(pairs, key=lambda p: order[p[0]])


def _cost_figure(runs, summary, out, t_cost, error, written):
    """Accuracy against wall seconds per simulated second (wall per step / dt) where the
    scene's runs step in time, per step for static runs."""
    for scene, rs in runs.groupby("scene"):
        s = summary[summary["scene"] == scene].dropna(subset=["t"])
        if s.empty or error not in s:
            continue
        t = t_cost if t_cost is not None else float(s["t"].max())
        at = s[np.isclose(s["t"].astype(float), t)][["run_dir", error]]
        pts = rs.merge(at, on="run_dir", how="left").reset_index(drop=True)
        broken = pts[error] > BREAKDOWN  # past breakdown: no accuracy to weigh against cost
        pts.loc[broken, error] = np.nan
        cost = "wall_per_sim_s" if pts["wall_per_sim_s"].notna().any() else "wall_per_step_s"
        if pts[cost].notna().sum() < 1:
            written["skipped"].append(f"fig5 {scene}: no run has a wall time per step")
            continue
        fig, front = accuracy_vs_cost(pts, error, cost)
        unit = ("wall seconds per simulated second (wall per step / dt)"
                if cost == "wall_per_sim_s" else "wall seconds per step")
        missing = pts.loc[pts[cost].isna(), "series"].tolist()
        _png(fig, out / f"fig5_accuracy_cost_{scene}.png", written, f"fig5_{scene}",
             f"{scene}: {error} at t = {t:g} s against {unit}, one point per run "
             "(x: not ok; no point: no error at that time); the dashed line is the Pareto front."
             + (f" Not shown (no wall time): {', '.join(missing)}." if missing else "")
             + (f" Past breakdown ({error} > {BREAKDOWN:g}, not drawn): "
                f"{', '.join(pts.loc[broken, 'series'])}." if broken.any() else ""))
        pareto = pts.assign(pareto=front)[["series", "status", cost, error, "pareto"]]
        _csv(pareto, out / f"pareto_{scene}.csv", written, f"pareto_{scene}",
             f"{scene}: the points of fig5 and whether each is on the Pareto front.")


def _convergence(runs, summary, out, written):
    s = summary.dropna(subset=["t"]).copy()
    if s.empty:
        return
    s["h"] = np.where(s["scene"] == "static_disorder", 1.0 / runs.set_index("run_dir").loc[
        s["run_dir"], "n"].to_numpy(float), s["dx"].astype(float))
    s = s.sort_values("t").groupby("run_dir").tail(1)
    for scene, g in s.groupby("scene"):
        if g["h"].nunique() < 2:
            continue
        if scene == "static_disorder":
            g = g.merge(runs[["run_dir", "eps"]], on="run_dir", suffixes=("", "_r"))
            g["label"] = g["label"] + ", eps=" + g["eps"].astype(str)
        errs = [e for e in ("err_grad_vx", "err_lap_vx", "err_grad1_vx") if e in g]
        orders = pd.concat([tables.observed_orders(g, "h", e, ["label"]) for e in errs])
        _csv(orders, out / f"orders_{scene}.csv", written, f"orders_{scene}",
             f"{scene}: observed orders between consecutive resolutions.")
        _png(convergence(g, "h", errs[:2]), out / f"fig6_convergence_{scene}.png", written,
             f"fig6_{scene}", f"{scene}: relative L2 errors against dx (log-log) with O(dx) and "
             "O(dx^2) guides; the observed orders are in the CSV.")


def _md_table(df) -> str:
    if _has_tabulate():  # blanks, not "nan"
        return df.astype(object).where(df.notna(), None).to_markdown(index=False, floatfmt=".3g")
    return "```\n" + df.to_string(index=False) + "\n```"


def _markdown(runs, out, written):
    lines = ["# taichi_sph2 report", ""]
    counts = runs["status"].value_counts()
    cols = [c for c in ("series", "scene", "status", "t_fail", "run_id") if c in runs]
    lines += ["## Runs", "", f"{len(runs)} runs below the given directories: "
              + ", ".join(f"{n} {st}" for st, n in counts.items()) + ".", "",
              _md_table(runs.sort_values(["scene", "series"], na_position="last")[cols]), ""]
    bad = runs[runs["status"] != "ok"]
    if len(bad):
        reason = bad["reason"].fillna("").astype(str).str.replace("|", "/").str.slice(0, 160)
        lines += ["## Runs not ok", "", "Failed, diverged, interrupted, incomplete (no "
                  "result.json) and damaged (a file could not be read: skipped) runs.", "",
                  _md_table(bad.assign(reason=reason)[["status", "series", "t_fail", "reason",
                                                        "run_dir"]]), ""]
    if written["skipped"]:
        lines += ["## Figures not drawn", ""] + [f"- {w}" for w in written["skipped"]] + [""]
    for key, path in written["tables"].items():
        lines += [f"## {key}", "", written["notes"][key], "", f"[{path.name}]({path.name})", ""]
        df = pd.read_csv(path)
        if len(df) <= 40 and len(df.columns) <= MD_MAX_COLS:
            lines += [_md_table(df), ""]
        else:
            lines += [f"({len(df)} rows x {len(df.columns)} columns: see the CSV.)", ""]
    for key, path in written["figures"].items():
        lines += [f"## {key}", "", f"![{key}]({path.name})", "", written["notes"][key], ""]
    md = "\n".join(lines)
    _atomic(out / "report.md", lambda tmp: Path(tmp).write_text(md))
    html = ["<html><head><meta charset='utf-8'><title>taichi_sph2 report</title></head><body>"]
    for key, path in written["figures"].items():
        b64 = base64.b64encode(path.read_bytes()).decode()
        html += [f"<h2>{key}</h2><img src='data:image/png;base64,{b64}'/><p>{written['notes'][key]}</p>"]
    for key, path in written["tables"].items():
        html += [f"<h2>{key}</h2><p>{written['notes'][key]}</p>",
                 pd.read_csv(path).to_html(index=False, float_format=lambda v: f"{v:.3g}")]
    _atomic(out / "report.html", lambda tmp: Path(tmp).write_text("\n".join(html + ["</body></html>"])))
    written["report"] = out / "report.md"


def _has_tabulate() -> bool:
    try:
        import tabulate  # noqa: F401

        return True
    except ImportError:
        return False
