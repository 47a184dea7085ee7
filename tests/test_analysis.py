"""The analysis package on a real tiny sweep made by the package itself."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from analysis import build_report, collect
from analysis.tables import pareto_front

SWEEP_ARGS = ["-m", "scene=taylor_green_kinematic", "regularizer=none,adaptive_paper,fixed_lam1e-4",
              "scene.dx=0.1", "scene.t_end=0.3", "output.output_times=[0.1,0.2,0.29]"]


@pytest.fixture(scope="module")
def sweep(tmp_path_factory):
    root = tmp_path_factory.mktemp("sweep")
    out = subprocess.run([sys.executable, "-m", "taichi_sph2", *SWEEP_ARGS,
                          f"hydra.sweep.dir={root}/kin"], capture_output=True, text=True,
                         cwd=root, timeout=600)
    assert out.returncode == 0, out.stderr[-2000:]
    # a diverged run (tiny threshold) and an empty directory next to it
    out = subprocess.run([sys.executable, "-m", "taichi_sph2", "scene=taylor_green_kinematic",
                          "scene.dx=0.1", "scene.t_end=0.3", "output.diverge_threshold=0.02",
                          f"hydra.run.dir={root}/diverged"], capture_output=True, text=True,
                         cwd=root, timeout=600)
    assert out.returncode in (0, 3), out.stderr[-2000:]  # 3: the run's status is diverged
    (root / "empty").mkdir()
    return root


@pytest.mark.slow   # default tier under 3 min on the 2-core machine (tiering of 2026-12-20)
def test_collected_tables_match_each_runs_metrics(sweep):
    runs, metrics = collect([sweep / "kin"])
    assert len(runs) == 3
    assert set(runs["label"]) == {"none", "adaptive_paper", "fixed(lam=1e-04)"}
    for _, r in runs.iterrows():
        own = pd.read_csv(Path(r["run_dir"]) / "metrics.csv")
        mine = metrics[metrics["run_dir"] == r["run_dir"]].reset_index(drop=True)
        assert len(mine) == len(own)
        assert np.allclose(mine["err_lap_vx"], own["err_lap_vx"], rtol=0, atol=0)
        assert (mine["label"] == r["label"]).all()


@pytest.mark.slow   # default tier under 3 min on the 2-core machine (tiering of 2026-12-20)
def test_report_writes_every_table_and_figure(sweep):
    out = sweep / "report"
    w = build_report([sweep], out, t_fields=0.29)
    summary = pd.read_csv(out / "err_summary.csv")
    ok = summary[summary["status"] == "ok"]
    assert len(ok) == 3 * 3  # three ok runs x three output times
    for _, row in ok.iterrows():
        own = pd.read_csv(Path(row["run_dir"]) / "metrics.csv")
        ref = own[np.isclose(own["t"], row["t"])]["err_grad_vx"].iloc[0]
        assert row["err_grad_vx"] == pytest.approx(ref, rel=1e-12)
    kin = pd.read_csv(out / "kinematic_table.csv", index_col=0)
    # the diverged run is a second "none" of the scene: rows are told apart by their overrides
    assert {"none", "adaptive_paper", "fixed(lam=1e-04)"} <= {s.split(" [")[0] for s in kin.index}
    assert "err_grad1_vx@t=0.2" in kin.columns and "cond_max@t=0.29" in kin.columns
    for key in ("fig1_taylor_green_kinematic", "fig2_taylor_green_kinematic",
                "fig3_taylor_green_kinematic", "fig4_taylor_green_kinematic",
                "fig5_taylor_green_kinematic"):
        assert Path(w["figures"][key]).stat().st_size > 10_000
    md = (out / "report.md").read_text()
    assert "fig3_errors_taylor_green_kinematic.png" in md and "diverged" in md
    assert (out / "report.html").stat().st_size > 50_000


@pytest.mark.slow   # default tier under 3 min on the 2-core machine (tiering of 2026-12-22)
def test_figures_hold_the_expected_series(sweep):
    from analysis.figures.timeseries import error_timeseries, n_series

    runs, metrics = collect([sweep / "kin"])
    labels = ["none", "adaptive_paper", "fixed(lam=1e-04)"]
    fig = error_timeseries(metrics, labels)
    assert n_series(fig) == 2 * 3 * 2  # (L2 + max) per panel, 2 rows x 3 regularizers


@pytest.mark.slow   # default tier under 3 min on the 2-core machine (tiering of 2026-12-22)
def test_diverged_run_is_reported_not_fatal(sweep):
    runs, _ = collect([sweep])
    d = runs[runs["run_dir"].str.endswith("diverged")].iloc[0]
    assert d["status"] == "diverged" and d["t_fail"] is not None and d["t_fail"] < 0.3
    res = json.loads((Path(d["run_dir"]) / "result.json").read_text())
    assert "above" in res["info"]["reason"]


def test_empty_directory_gives_a_clear_message(tmp_path):
    with pytest.raises(SystemExit, match="no runs found"):
        build_report([tmp_path], tmp_path / "r")
    assert not (tmp_path / "r").exists()   # nothing written for a refused report
    out = subprocess.run([sys.executable, "-m", "analysis", "report", str(tmp_path)],
                         capture_output=True, text=True)
    assert out.returncode != 0 and "no runs found" in out.stderr


def test_a_path_that_is_not_there_is_one_line_and_writes_nothing(tmp_path):
    """Issue #41: ``taichi-sph2-report /missing`` made /missing/report (or, where it could
    not, printed a traceback) before it said that no runs were found."""
    missing = tmp_path / "missing"
    out = subprocess.run([sys.executable, "-m", "analysis", "report", str(missing)],
                         capture_output=True, text=True)
    assert out.returncode != 0, out.stderr
    assert out.stderr.strip().splitlines() == [
        f"error: no such run or sweep directory: {missing}"], out.stderr
    assert not missing.exists()


def test_codes_pareto_marks_the_front_over_all_codes_per_panel():
    """The code-against-code figure (benchmarks/pareto_tgv.py) draws one panel per time and
    marks, in each, the points no other point beats on both cost and error, whichever code."""
    from analysis.figures.cost import codes_pareto

    df = pd.DataFrame({"code": ["a", "a", "b", "b"], "variant": ["a1", "a2", "b1", "b2"],
                       "cost_s_per_s": [1.0, 10.0, 2.0, 5.0],
                       "e1": [0.5, 0.01, 0.6, 0.02], "e2": [0.5, 0.3, 0.1, np.nan]})
    fig, fronts = codes_pareto(df, ["e1", "e2"], ["t1", "t2"])
    assert len(fig.axes) == 2
    assert fronts[0].tolist() == [True, True, False, True]   # b1 beaten by a1; b2 by none
    assert fronts[1].tolist() == [True, False, True, False]  # a2 beaten by b1; b2 no error


def test_pareto_front_on_a_constructed_example():
    cost = [1.0, 2.0, 3.0, 1.5, 4.0, np.nan]
    err = [5.0, 2.0, 1.0, 6.0, 1.0, 0.1]
    # (1,5) (2,2) (3,1) are the front; (1.5,6) is dominated by (1,5); (4,1) by (3,1); NaN never
    assert pareto_front(cost, err).tolist() == [True, True, True, False, False, False]


def test_oracle_ratios_on_a_constructed_table():
    from analysis.oracle import case_key, oracle_table, worst_ratio

    assert case_key("regularizer=fixed regularizer.lam=0.1 scene.k=3") == "scene.k=3"
    runs = pd.DataFrame({"run_dir": list("abcd"), "overrides": [
        "regularizer=fixed_lam1e-4", "regularizer=fixed_lam1e-2", "regularizer=none",
        "regularizer=adaptive"]})
    summary = pd.DataFrame({
        "run_dir": list("abcd") * 2, "t": [0.1] * 4 + [0.2] * 4,
        "label": ["fixed(lam=1e-04)", "fixed(lam=1e-02)", "none", "adaptive"] * 2,
        "regularizer": ["fixed", "fixed", "none", "adaptive"] * 2,
        "lam": [1e-4, 1e-2, np.nan, np.nan] * 2,
        "err_lap_vx": [1.0, 2.0, 0.5, 3.0, 4.0, 1.0, 8.0, 1.5]})
    tab = oracle_table(runs, summary, "err_lap_vx")
    r = tab.set_index(["t", "label"])["ratio"]
    assert r[(0.1, "none")] == 0.5 and r[(0.1, "adaptive")] == 3.0
    assert r[(0.2, "none")] == 8.0 and r[(0.2, "adaptive")] == 1.5
    assert tab[tab["t"] == 0.2]["oracle_lam"].iloc[0] == 1e-2
    w = worst_ratio(tab).set_index("label")
    assert w.loc["none", "worst_ratio"] == 8.0 and w.loc["none", "t"] == 0.2


def test_runs_from_before_the_adaptive_rule_are_labelled_as_the_paper_rule(tmp_path):
    """A run directory written before ``adaptive`` had a ``rule`` (its config has no such key)
    ran the paper's lambda: it is reported as ``adaptive_paper``; a present run with the default
    rule stays ``adaptive`` and one with ``rule=paper`` from the command line says so. A
    ``kalman`` run from before the gate (no ``tau``) is ``kalman_ungated``."""
    cases = {
        "old": ({"name": "adaptive", "kappa_lambda": 1.0}, ["regularizer=adaptive"]),
        "old_opt": ({"name": "adaptive", "kappa_lambda": 3.0},
                    ["regularizer=adaptive", "regularizer.kappa_lambda=3"]),
        "new": ({"name": "adaptive", "rule": "kalman"}, ["regularizer=adaptive"]),
        "new_paper": ({"name": "adaptive", "rule": "paper"},
                      ["regularizer=adaptive", "regularizer.rule=paper"]),
        "fi": ({"name": "none", "rule": None}, ["regularizer=none"]),
        "old_kalman": ({"name": "kalman", "prior_var": 0.01}, ["regularizer=kalman"]),
        "new_kalman": ({"name": "kalman", "tau": 0.3}, ["regularizer=kalman"]),
    }
    for name, (reg, overrides) in cases.items():
        d = tmp_path / name
        (d / ".hydra").mkdir(parents=True)
        (d / "result.json").write_text(json.dumps({"status": "ok", "config": {"regularizer": reg}}))
        (d / ".hydra" / "overrides.yaml").write_text("".join(f"- {o}\n" for o in overrides))
    runs, _ = collect([tmp_path])
    got = dict(zip(runs["run_id"], zip(runs["label"], runs["rule"])))
    assert got["old"] == ("adaptive_paper", "paper")
    assert got["old_opt"] == ("adaptive_paper(kappa_lambda=3)", "paper")
    assert got["new"] == ("adaptive", "kalman")
    assert got["new_paper"] == ("adaptive(rule=paper)", "paper")
    assert got["fi"][0] == "none"
    assert got["old_kalman"][0] == "kalman_ungated" and got["new_kalman"][0] == "kalman"


def test_free_surface_table_on_constructed_runs():
    """One row per run with n_surface: the last row's errors, the dam break's front at the
    last row inside the experiment's range (err_front NaN after it), the largest surface
    kappa with infinite rows counted apart, the median lambda; runs without n_surface none."""
    import pandas as pd

    from analysis.tables import free_surface

    runs = pd.DataFrame({"run_dir": ["a", "b", "c"], "scene": ["elliptical_drop", "dam_break",
                                                                 "taylor_green"],
                         "series": ["none", "adaptive", "none"], "status": ["ok", "diverged", "ok"],
                         "t_fail": [np.nan, 0.3, np.nan], "wall_s": [1.0, 2.0, 3.0]})
    metrics = pd.DataFrame({
        "run_dir": ["a", "a", "b", "b", "b", "c"], "t": [0.0, 1.0, 0.0, 0.1, 0.2, 0.0],
        "n_surface": [10, 12, 5, 7, 6, np.nan], "err_semi_major": [0.0, 0.004, np.nan, np.nan,
                                                                  np.nan, np.nan],
        "err_u": [0.0, 0.05, np.nan, np.nan, np.nan, 0.1],
        "T": [np.nan, np.nan, 0.0, 1.0, 2.0, np.nan], "front": [np.nan, np.nan, 1.0, 1.5, 2.5, np.nan],
        "err_front": [np.nan, np.nan, 0.0, 0.1, np.nan, np.nan],
        "surface_cond_max": [5.0, 50.0, 7.0, np.inf, 9.0, np.nan],
        "surface_lam_median": [0.0, 0.0, 0.1, 0.3, 0.2, np.nan]})
    tab = free_surface(runs, metrics).set_index("scene")
    assert list(tab.index) == ["dam_break", "elliptical_drop"]
    drop, dam = tab.loc["elliptical_drop"], tab.loc["dam_break"]
    assert (drop.err_semi_major, drop.err_u, drop.n_surface_max) == (0.004, 0.05, 12)
    assert (dam["T"], dam.front, dam.err_front) == (1.0, 1.5, 0.1)
    assert (dam.surface_cond_max, dam.surface_cond_inf_rows, dam.surface_lam_median) == (9.0, 1, 0.2)
    assert dam.status == "diverged" and dam.t_last == 0.2


def test_summary_carries_err_u_of_the_run(tmp_path):
    """Issue #41: summary.csv had no ERR u, the README's headline metric; it now has the
    run's own err_u at the summary's time."""
    from helpers import run_job

    run_job(tmp_path / "run", ["debug=tiny"])
    build_report([tmp_path / "run"], tmp_path / "report")
    s = pd.read_csv(tmp_path / "report" / "summary.csv")
    own = pd.read_csv(tmp_path / "run" / "metrics.csv")
    ref = own[np.isclose(own["t"], s["t"].iloc[0])]["err_u"].iloc[0]
    assert s["err_u"].iloc[0] == pytest.approx(ref, rel=1e-12) and ref > 0
