"""The report on damaged, failed and mixed run directories (issue #14 items 4 and 9), built by
hand (JSON + CSV written here): no Taichi, well under a second each."""

import json
import logging
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from analysis import build_report, collect

COLS = ["t", "step", "output", "err_grad_vx", "err_grad1_vx", "err_lap_vx", "err_grad_p",
        "e_grad_vx_linf", "e_grad_vx_p50", "e_grad_vx_p99", "e_lap_vx_linf", "e_lap_vx_p50",
        "e_lap_vx_p99", "err_x_xx", "err_x_yy", "err_x_2xy", "lam_median", "cond_max",
        "wall_total_s", "wall_first_step_s"]


def _row(t, step, err, output=True):
    vals = {"t": t, "step": step, "output": output, "err_grad_vx": err, "err_grad1_vx": 2 * err,
            "err_lap_vx": 3 * err, "err_grad_p": err / 2, "e_grad_vx_linf": 4 * err,
            "e_grad_vx_p50": err / 2, "e_grad_vx_p99": 2 * err, "e_lap_vx_linf": 8 * err,
            "e_lap_vx_p50": err, "e_lap_vx_p99": 5 * err, "err_x_xx": err, "err_x_yy": err,
            "err_x_2xy": err, "lam_median": 1e-4, "cond_max": 50.0,
            "wall_total_s": 1.0 + 0.1 * step, "wall_first_step_s": 1.0}
    return vals


def make_run(root, name, reg="none", status="ok", scene="taylor_green", errs=(0.1, 0.12, 0.15),
             times=(0.0, 0.1, 0.2), overrides=(), info=None, wall=True, snaps=(), dt=0.01,
             cols=COLS):
    """A run directory as the runner writes it: result.json (unless status is None), a
    flushed metrics.csv (unless errs is None), .hydra/overrides.yaml, snapshots."""
    d = Path(root) / name
    (d / ".hydra").mkdir(parents=True)
    ov = [f"regularizer={reg}", *overrides]
    (d / ".hydra" / "overrides.yaml").write_text("".join(f"- {o}\n" for o in ov))
    if status is not None:
        inf = {"n_particles": 100, "n_steps": int(round(max(times) / dt)), "dt": dt, **(info or {})}
        (d / "result.json").write_text(json.dumps({
            "status": status, "info": inf, "wall_s": 3.0,
            "config": {"regularizer": {"name": reg}, "scene": {"name": scene, "dx": 0.1},
                       "time": {"dt": dt}}}))
    if errs is not None:
        cols = [c for c in cols if wall or not c.startswith("wall_")]
        lines = [",".join(cols)]
        for k, (t, e) in enumerate(zip(times, errs)):
            r = _row(t, int(round(t / dt)), e)
            lines.append(",".join(str(r[c]) for c in cols))
        (d / "metrics.csv").write_text("\n".join(lines) + "\n")
    for t in snaps:
        (d / "snapshots").mkdir(exist_ok=True)
        x = np.random.default_rng(0).uniform(-1, 1, (50, 2))
        lam = np.full(50, 1e-3 if reg != "none" else 0.0)
        np.savez(d / "snapshots" / f"t_{t:.4f}.npz", t=t, x=x, lam=lam, e_grad=np.full(50, 0.1))
    return d


def _md(out):
    return (Path(out) / "report.md").read_text()


def test_sweep_with_a_failed_run_and_no_wall_time_reports(tmp_path):
    """The h/dx sweep: one ok run with metrics, one failed run with a result.json only, one
    without wall columns; a run of another scene and two runs sharing a label."""
    sw = tmp_path / "sw"
    make_run(sw, "0", overrides=["kernel.h_over_dx=1.2"])
    make_run(sw, "1", status="failed", errs=None, overrides=["kernel.h_over_dx=0.1"],
             info={"reason": "LinAlgError: Singular matrix"})
    make_run(sw, "2", reg="kalman", wall=False)
    make_run(sw, "3", scene="static_disorder", times=(0.0,), errs=(0.2,))
    inc = make_run(sw, "4", reg="gcv", status=None, times=(0.0,), errs=(0.2,))  # still running
    (inc / ".hydra" / "config.yaml").write_text("scene: {name: taylor_green, dx: 0.1}\n")
    w = build_report([sw], tmp_path / "rep")
    assert "fig5_taylor_green" in w["figures"]
    par = pd.read_csv(tmp_path / "rep" / "pareto_taylor_green.csv")
    assert len(par) == 4 and par["pareto"].sum() == 1  # only one run has a wall time and error
    md = _md(tmp_path / "rep")
    notok = md.split("## Runs not ok")[1].split("\n## ")[0]
    assert "failed" in notok and "Singular matrix" in notok and "incomplete" in notok
    runs, _ = collect([sw])
    # the two "none" runs are told apart by the override in which they differ
    tg = runs[(runs["label"] == "none") & (runs["scene"] == "taylor_green")]
    assert sorted(tg["series"]) == [
        "none [kernel.h_over_dx=0.1]", "none [kernel.h_over_dx=1.2]"]


@pytest.mark.parametrize("damage", ["result", "metrics", "value"])
def test_corrupt_file_is_skipped_with_one_warning_naming_it(tmp_path, caplog, damage):
    sw = tmp_path / "sw"
    make_run(sw, "good")
    bad = make_run(sw, "bad", reg="kalman")
    if damage == "result":
        f = bad / "result.json"
        f.write_text(f.read_text()[:40])  # cut off mid-object
    elif damage == "metrics":
        f = bad / "metrics.csv"
        f.write_bytes(b"t,step,err_grad_vx\n0.0,0,\xff\xfe garbage\n")
    else:
        f = bad / "metrics.csv"
        f.write_text("t,step,err_grad_vx\n0.0,0,0.1\n0.1,1,0.1x2\n")
    with caplog.at_level(logging.WARNING, logger="analysis"):
        build_report([sw], tmp_path / "rep")
    named = [r for r in caplog.records if str(f) in r.getMessage()]
    assert len(named) == 1 and "\n" not in named[0].getMessage()
    runs, _ = collect([sw])
    assert runs.set_index("run_id").loc["bad", "status"] == "damaged"
    notok = _md(tmp_path / "rep").split("## Runs not ok")[1]
    assert "damaged" in notok and str(f) in notok


def test_partial_last_row_and_short_rows_are_never_read(tmp_path, caplog):
    """metrics.csv is flushed a row at a time: a killed run leaves a last line without its
    newline ("0." of 0.00187); a row with too few fields is dropped too."""
    d = make_run(tmp_path, "r", times=(0.0, 0.1), errs=(0.002, 0.00187))
    text = (d / "metrics.csv").read_text()
    full = text.splitlines()
    short = ",".join(full[2].split(",")[:5])
    partial = full[2].replace("0.00187", "0.")
    (d / "metrics.csv").write_text("\n".join([full[0], full[1], short, full[2]]) + "\n" + partial)
    with caplog.at_level(logging.WARNING, logger="analysis"):
        runs, metrics = collect([tmp_path])
    assert metrics["err_grad_vx"].tolist() == [0.002, 0.00187]
    assert runs["t_last"].iloc[0] == 0.1
    msgs = " ".join(r.getMessage() for r in caplog.records)
    assert "partial last line" in msgs and "field count" in msgs


def test_no_csv_has_an_unnamed_index_column(tmp_path):
    sw, kin = tmp_path / "sw", "taylor_green_kinematic"
    make_run(sw, "0", scene=kin)
    make_run(sw, "1", reg="fixed", overrides=["regularizer.lam=1e-4"], scene=kin)
    make_run(sw, "2", reg="kalman", status="diverged", errs=(0.1, 5.0), times=(0.0, 0.1),
             info={"t_fail": 0.1}, scene=kin)
    w = build_report([sw], tmp_path / "rep")
    csvs = list((tmp_path / "rep").glob("*.csv"))
    assert len(csvs) >= 5 and "kinematic_table" in w["tables"]
    for f in csvs:
        cols = pd.read_csv(f).columns
        assert not any(str(c).startswith("Unnamed") for c in cols), (f.name, list(cols))
    kin = pd.read_csv(tmp_path / "rep" / "kinematic_table.csv")
    assert kin.columns[0] == "series"


def test_fig3_wraps_at_four_columns_and_stops_at_breakdown(tmp_path):
    from analysis.figures.timeseries import error_timeseries

    regs = [f"r{k}" for k in range(10)]
    for reg in regs:
        make_run(tmp_path, reg, reg=reg)
    make_run(tmp_path, "blow", reg="blow", status="diverged", times=(0.0, 0.1, 0.2, 0.3),
             errs=(0.1, 0.5, 1e3, 1e27), info={"t_fail": 0.3})
    _, metrics = collect([tmp_path])
    labels = sorted(metrics["label"].unique())
    fig = error_timeseries(metrics, labels)
    visible = [ax for ax in fig.axes if ax.get_visible()]
    assert len(visible) == 2 * 11
    cols = {round(ax.get_position().x0, 3) for ax in visible}
    assert len(cols) == 4
    assert fig.get_size_inches()[0] <= 4 * 3.3
    blow = [ax for ax in visible if ax.get_title().startswith("blow")]
    ys = np.concatenate([ln.get_ydata() for ax in blow for ln in ax.get_lines()])
    assert ys.max() < 1e3  # err_grad 1e3 at t=0.2 (and 1e27) are past the breakdown
    # one y scale per error (ERR grad block, then ERR lap block)
    assert len({ax.get_ylim() for ax in visible[:11]}) == 1
    assert len({ax.get_ylim() for ax in visible[11:]}) == 1
    assert visible[0].get_ylim() != visible[11].get_ylim()


def test_fields_use_the_nearest_snapshot_and_say_so(tmp_path):
    sw = tmp_path / "sw"
    make_run(sw, "0", snaps=(0.1, 0.2))
    make_run(sw, "1", reg="adaptive_paper", snaps=(0.1, 0.2))
    w = build_report([sw], tmp_path / "rep", t_fields=0.29)
    assert "fig1_taylor_green" in w["figures"] and "fig2_taylor_green" in w["figures"]
    note = w["notes"]["fig1_taylor_green"]
    assert "t = 0.2 s" in note and "0.29" in note
