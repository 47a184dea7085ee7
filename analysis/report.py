"""``python -m analysis report RUN_OR_SWEEP_DIR... [-o OUT]``: tables (CSV), figures (PNG) and
``report.md`` / ``report.html`` with one sentence under each saying what it shows.

Every figure and table is produced from the collected run directories only. Diverged,
interrupted and incomplete runs appear with their status; they never stop the report.
"""

import base64
import math
from pathlib import Path

import numpy as np
import pandas as pd

from analysis import style, tables
from analysis.collect import collect
from analysis.figures.cost import accuracy_vs_cost, convergence
from analysis.figures.fields import load_snapshot, particle_maps
from analysis.figures.timeseries import component_errors, error_timeseries


def _order_labels(labels):
    def key(label):
        if label == "none":
            return (0, 0.0, label)
        if label.startswith("fixed"):
            try:
                return (1, float(label.split("=")[1].rstrip(")")), label)
            except (IndexError, ValueError):
                return (1, math.inf, label)
        return (2, 0.0, label)

    return sorted(set(labels), key=key)


def build_report(paths, out_dir, t_fields: float = 0.29, t_cost: float | None = None,
                 error: str = "err_grad_vx") -> dict:
    """Collect, write every table and figure, and return what was written."""
    style.apply()
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    runs, metrics = collect(paths)
    if runs.empty:
        raise SystemExit(f"no runs found below {', '.join(map(str, paths))} "
                         "(looked for result.json, metrics.csv or .hydra/)")
    written: dict = {"tables": {}, "figures": {}, "notes": {}}
    summary = tables.err_summary(runs, metrics)
    _csv(summary, out / "err_summary.csv", written, "err_summary",
         "Every run at every output time: errors, percentiles, lambda and kappa statistics.")
    for err in tables.ERRORS:
        piv = tables.err_table(summary, err)
        if not piv.empty and piv.drop(columns=["status", "t_fail"]).notna().any().any():
            _csv(piv, out / f"err_table_{err}.csv", written, f"err_table_{err}",
                 f"Relative L2 {err} per regularizer (rows) at the paper's output times.")
    _csv(tables.cost(runs), out / "cost.csv", written, "cost",
         "Particles, steps, wall seconds in total, per step and per effect, first step "
         "(includes compilation).")
    kin = tables.kinematic_table(summary)
    if not kin.empty:
        _csv(kin, out / "kinematic_table.csv", written, "kinematic_table",
             "Kinematic TGV (formulation §9.1.6): SPH(1)/SPH(2) gradient and Laplacian errors "
             "and max kappa(M) at t = 0.2, 0.29, 0.4, 0.5.")
    if len(metrics):
        labels = _order_labels(metrics["label"].dropna())
        for scene, ms in metrics.groupby("scene"):
            if ms["t"].nunique() < 2:
                continue
            lab = [l for l in labels if l in set(ms["label"])]
            fig = error_timeseries(ms, lab)
            _png(fig, out / f"fig3_errors_{scene}.png", written, f"fig3_{scene}",
                 f"{scene}: ERR grad v_x (top) and ERR lap v_x (bottom) against time, one panel "
                 "per regularizer; the band is the 50-99 % range of per-particle errors.")
            fig = component_errors(ms, lab)
            _png(fig, out / f"fig4_components_{scene}.png", written, f"fig4_{scene}",
                 f"{scene}: relative error of each Hessian component x = (u_xx, u_yy, 2u_xy).")
        _field_figures(runs, out, t_fields, written)
        _cost_figure(runs, summary, out, t_cost, error, written)
        _convergence(runs, summary, out, written)
    _oracle(runs, summary, out, written)
    _markdown(runs, out, written)
    return written


def _oracle(runs, summary, out, written):
    from analysis.oracle import oracle_table, worst_ratio

    for err in ("err_grad_vx", "err_lap_vx"):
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
            for case, gc in g.groupby("case"):
                ax.semilogy(gc["t"], gc["ratio"], marker=".", color=style.colour(label),
                            label=label if case == g["case"].iloc[0] else None, lw=1)
        ax.axhline(1.0, color="k", lw=0.8)
        ax.axhline(1.2 if "lap" in err else 1.1, color="k", ls="--", lw=0.8, label="goal")
        ax.set_xlabel("t [s]")
        ax.set_ylabel(f"{err} / oracle")
        ax.legend(fontsize=6, ncol=2)
        fig.tight_layout()
        _png(fig, out / f"fig7_oracle_{err}.png", written, f"fig7_oracle_{err}",
             f"Ratio of {err} to the per-time best fixed lambda (1 = oracle, dashed = goal).")


def _csv(df, path, written, key, note):
    df.to_csv(path)
    written["tables"][key] = path
    written["notes"][key] = note


def _png(fig, path, written, key, note):
    fig.savefig(path)
    style.plt.close(fig)
    written["figures"][key] = path
    written["notes"][key] = note


def _field_figures(runs, out, t, written):
    for scene, rs in runs.groupby("scene"):
        panels = []
        # the paper's rule (its config name, or adaptive(rule=paper) from an override)
        paper = next((lb for lb in ("adaptive_paper", "adaptive(rule=paper)") if lb in set(rs["label"])),
                     "adaptive_paper")
        for label in ("none", paper):
            for run_dir in rs[rs["label"] == label].sort_values("status", key=lambda s: s != "ok")["run_dir"]:
                snap = load_snapshot(run_dir, t)
                if snap is not None:
                    panels.append((label, snap))
                    break
        if len(panels) == 2:
            _png(particle_maps(panels, "lam", "lambda_i"), out / f"fig1_lambda_{scene}.png",
                 written, f"fig1_{scene}",
                 f"{scene}: particles coloured by lambda_i at t = {t} s (none left, the "
                 "paper's adaptive rule right, shared log scale; lambda = 0 shown at the floor).")
            _png(particle_maps(panels, "e_grad", "|grad v_x error| / (U k F)"),
                 out / f"fig2_grad_error_{scene}.png", written, f"fig2_{scene}",
                 f"{scene}: per-particle grad v_x error at t = {t} s, shared log scale.")


def _cost_figure(runs, summary, out, t_cost, error, written):
    for scene, rs in runs.groupby("scene"):
        s = summary[summary["scene"] == scene].dropna(subset=["t"])
        if s.empty or error not in s:
            continue
        t = t_cost if t_cost is not None else float(s["t"].max())
        at = s[np.isclose(s["t"], t)][["run_dir", error]]
        pts = rs.merge(at, on="run_dir", how="left")
        if pts["wall_per_step_s"].notna().sum() < 1:
            continue
        fig, front = accuracy_vs_cost(pts, error)
        _png(fig, out / f"fig5_accuracy_cost_{scene}.png", written, f"fig5_{scene}",
             f"{scene}: {error} at t = {t:g} s against wall seconds per step, one point per run "
             "(x: not ok, no error at that time); the dashed line is the Pareto front.")
        pts.assign(pareto=front)[["label", "status", "wall_per_step_s", error, "pareto"]].to_csv(
            out / f"pareto_{scene}.csv", index=False)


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


def _markdown(runs, out, written):
    lines = ["# taichi_sph2 report", ""]
    status = runs.groupby(["scene", "label"])[["status", "t_fail"]].first().reset_index()
    lines += ["## Runs", "", f"{len(runs)} runs below the given directories.", "",
              status.to_markdown(index=False) if _has_tabulate() else status.to_string(), ""]
    for key, path in written["tables"].items():
        lines += [f"## {key}", "", written["notes"][key], "", f"[{path.name}]({path.name})", ""]
        df = pd.read_csv(path)
        if len(df) <= 40:
            lines += [df.to_markdown(index=False, floatfmt=".3g") if _has_tabulate()
                      else "```\n" + df.to_string() + "\n```", ""]
    for key, path in written["figures"].items():
        lines += [f"## {key}", "", f"![{key}]({path.name})", "", written["notes"][key], ""]
    md = "\n".join(lines)
    (out / "report.md").write_text(md)
    html = ["<html><head><meta charset='utf-8'><title>taichi_sph2 report</title></head><body>"]
    for key, path in written["figures"].items():
        b64 = base64.b64encode(path.read_bytes()).decode()
        html += [f"<h2>{key}</h2><img src='data:image/png;base64,{b64}'/><p>{written['notes'][key]}</p>"]
    for key, path in written["tables"].items():
        html += [f"<h2>{key}</h2><p>{written['notes'][key]}</p>",
                 pd.read_csv(path).to_html(float_format=lambda v: f"{v:.3g}")]
    (out / "report.html").write_text("\n".join(html + ["</body></html>"]))
    written["report"] = out / "report.md"


def _has_tabulate() -> bool:
    try:
        import tabulate  # noqa: F401

        return True
    except ImportError:
        return False
