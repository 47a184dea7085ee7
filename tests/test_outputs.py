"""Run outputs are safe: a rejected run deletes nothing that was there before, a full disk
leaves complete (or no) files and a result naming the failure, exit codes follow the status,
the last line tells status, time reached, errors and wall time, and long runs show progress."""

import errno
import io
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from helpers import compose_cfg
from taichi_sph2.job import build_run
from taichi_sph2.io import writer as writer_mod

TINY = ["debug=tiny"]


def _cli(args, cwd):
    env = {**os.environ, "TI_SKIP_VERSION_CHECK": "ON", "ENABLE_TAICHI_HEADER_PRINT": "0"}
    return subprocess.run([sys.executable, "-m", "taichi_sph2", *args], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=600)


def _last_line(out):
    return [ln for ln in (out.stdout + out.stderr).splitlines() if ln.strip()][-1]


# -- data loss (issue #14 item 2) ----------------------------------------------------------

def test_rejected_run_keeps_an_existing_directory_and_its_files(tmp_path):
    run_dir = tmp_path / "L"
    run_dir.mkdir()
    (run_dir / "important.log").write_text("x\n")
    out = _cli(["scene.dx=0", *TINY, f"hydra.run.dir={run_dir}"], cwd=tmp_path)
    assert (run_dir / "important.log").read_text() == "x\n"
    assert sorted(p.name for p in run_dir.iterdir()) == ["important.log"]  # Hydra's files gone
    assert out.returncode == 2, out.stderr[-2000:]


# -- full disk (item 3) --------------------------------------------------------------------

def _job(out_dir, overrides=TINY):
    job = build_run(compose_cfg(overrides), Path(out_dir))
    job.execute()
    return job


def _used(d: Path) -> int:
    return sum(p.stat().st_size for p in d.rglob("*") if p.is_file())


def _full_disk(monkeypatch, run_dir: Path, limit: int):
    """The writer's disk holds ``limit`` bytes under ``run_dir``: a write past it writes what
    fits (a partial write), the next one fails with ENOSPC; truncation and unlinking free space."""
    real = os.write

    def write(fd, data):
        free = limit - _used(run_dir)
        if free <= 0:
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        return real(fd, bytes(data[:free]))

    monkeypatch.setattr(writer_mod, "_write", write)


def _check_run_dir(d: Path, ref: Path, reason: str = "No space left on device"):
    res = json.loads((d / "result.json").read_text())  # complete JSON
    assert res["status"] == "failed"
    assert reason in res["info"]["reason"]
    assert not list(d.rglob(".*.tmp"))  # no temporary file left behind
    ref_snap = {p.name: np.load(p) for p in (ref / "snapshots").glob("*.npz")}
    for p in (d / "snapshots").glob("*.npz"):  # each snapshot complete or absent
        with np.load(p) as z:
            assert sorted(z.files) == sorted(ref_snap[p.name].files)
            np.testing.assert_array_equal(z["x"], ref_snap[p.name]["x"])
    text = (d / "metrics.csv").read_text() if (d / "metrics.csv").exists() else ""
    assert text.endswith("\n") or text == ""  # no half-written row
    if text:
        m, m_ref = pd.read_csv(d / "metrics.csv"), pd.read_csv(ref / "metrics.csv")
        assert 1 <= len(m) < len(m_ref)
        pd.testing.assert_frame_equal(m[["t", "step", "err_grad_vx"]],
                                      m_ref[["t", "step", "err_grad_vx"]].iloc[:len(m)])


@pytest.mark.slow   # default tier under 3 min on the 2-core machine (tiering of 2026-12-20)
def test_full_disk_keeps_rows_complete_files_and_the_reason(tmp_path, monkeypatch):
    ref = tmp_path / "ref"
    _job(ref)
    lines = (ref / "metrics.csv").read_bytes().splitlines(keepends=True)
    base = (ref / "pipeline.json").stat().st_size
    snap = min(p.stat().st_size for p in (ref / "snapshots").glob("*.npz"))
    R = writer_mod.RESERVE  # held during the run, freed for result.json
    cases = {  # the disk fills in the middle of a metrics row / of a snapshot; or so early
        # that no reserve fits and only a short result.json does
        "row": R + base + sum(map(len, lines[:3])) + len(lines[3]) // 2,
        "snapshot": R + base + sum(map(len, lines[:4])) + snap // 2,
        "no_reserve": base + len(lines[0]) + len(lines[1]) // 2,
    }
    for name, limit in cases.items():
        d = tmp_path / name
        d.mkdir()
        _full_disk(monkeypatch, d, limit)
        job = _job(d)
        monkeypatch.undo()
        assert job.status == "failed", name
        _check_run_dir(d, ref)


def _file_size_limit(limit: int):
    """preexec_fn: the kernel refuses every write that would make a file larger than ``limit``
    bytes (RLIMIT_FSIZE; SIGXFSZ ignored, so the write fails with EFBIG instead of killing
    the process). Any user may lower its own limit: no root, no mount."""
    import resource
    import signal

    def set_limit():
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))

    return set_limit


@pytest.mark.slow   # default tier under 3 min on the 2-core machine (tiering of 2026-12-22)
def test_file_size_limit_leaves_a_readable_result(tmp_path):
    """A real kernel-enforced write failure through the CLI (the old reproduction mounted a
    full tmpfs and ran only as root): under a 4 KiB file-size limit, the first metrics rows
    fit, the snapshot at t = 0.002 (14 kB) and result.json (7 kB) do not. The run ends
    ``failed`` (exit 1) naming the error, with complete rows, no half file, no temporary file
    and the short result.json. Hydra's .hydra/ (its hydra.yaml is 9 kB) and Taichi's offline
    cache (its files would be cut at the limit) are off."""
    ref, d = tmp_path / "ref", tmp_path / "run"
    _job(ref)
    env = {**os.environ, "TI_SKIP_VERSION_CHECK": "ON", "ENABLE_TAICHI_HEADER_PRINT": "0"}
    out = subprocess.run([sys.executable, "-m", "taichi_sph2", *TINY, "hydra.output_subdir=null",
                          "runtime.offline_cache=false", f"hydra.run.dir={d}"], cwd=tmp_path,
                         env=env, capture_output=True, text=True, timeout=600,
                         preexec_fn=_file_size_limit(4096))
    assert out.returncode == 1, out.stdout[-2000:] + out.stderr[-2000:]
    _check_run_dir(d, ref, reason=os.strerror(errno.EFBIG))
    assert not list(d.glob("snapshots/*"))  # the snapshot that did not fit is absent


def test_metrics_row_that_fails_is_truncated_away(tmp_path, monkeypatch):
    w = writer_mod.RunWriter(tmp_path)
    w.row({"t": 0.0, "e": 1.0})
    before = (tmp_path / "metrics.csv").read_bytes()

    def write(fd, data):  # half the row reaches the disk, then the disk is full
        os.write(fd, bytes(data[: len(data) // 2]))
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(writer_mod, "_write", write)
    with pytest.raises(OSError):
        w.row({"t": 0.1, "e": 2.0})
    monkeypatch.undo()
    assert (tmp_path / "metrics.csv").read_bytes() == before
    w.row({"t": 0.2, "e": 3.0})
    w.close()
    assert list(pd.read_csv(tmp_path / "metrics.csv")["t"]) == [0.0, 0.2]


def test_git_commit_says_when_the_tree_was_edited(tmp_path):
    """A clean checkout gives its HEAD; an edited tracked file appends -dirty (an untracked one
    does not); outside a checkout it is unknown."""
    import subprocess

    def git(*args):
        subprocess.run(["git", *args], cwd=tmp_path / "repo", check=True, capture_output=True)

    assert writer_mod.git_commit(tmp_path) == "unknown"
    (tmp_path / "repo").mkdir()
    git("init", "-q")
    (tmp_path / "repo" / "a.txt").write_text("1")
    git("add", "a.txt")
    git("-c", "user.name=t", "-c", "user.email=t@t", "commit", "-qm", "a")
    head = subprocess.run(["git", "rev-parse", "HEAD"], cwd=tmp_path / "repo", capture_output=True,
                          text=True, check=True).stdout.strip()
    assert writer_mod.git_commit(tmp_path / "repo") == head
    (tmp_path / "repo" / "b.txt").write_text("untracked")
    assert writer_mod.git_commit(tmp_path / "repo") == head
    (tmp_path / "repo" / "a.txt").write_text("2")
    assert writer_mod.git_commit(tmp_path / "repo") == head + "-dirty"


def test_result_records_the_commit_the_run_started_from(tmp_path, monkeypatch):
    """A commit made while a long run goes on is not its source: result.json keeps the
    commit read when the job started."""
    from helpers import run_job

    head = {"commit": "start-commit"}
    row = writer_mod.RunWriter.row

    def row_then_commit(self, r):  # a commit lands while the run writes its rows
        row(self, r)
        head["commit"] = "later-commit"

    monkeypatch.setattr(writer_mod, "git_commit", lambda: head["commit"])
    monkeypatch.setattr(writer_mod.RunWriter, "row", row_then_commit)
    res, _ = run_job(tmp_path / "run", ["debug=tiny", "scene=taylor_green_kinematic"])
    assert head["commit"] == "later-commit"
    assert res["git_commit"] == "start-commit"


# -- exit codes and the last line (item 6) ---------------------------------------------------

@pytest.mark.slow   # default tier under 3 min on the 2-core machine (tiering of 2026-12-22)
def test_ok_run_exits_0_and_its_last_line_tells_time_errors_and_wall(tmp_path):
    out = _cli([*TINY, f"hydra.run.dir={tmp_path}/ok"], cwd=tmp_path)
    assert out.returncode == 0, out.stderr[-2000:]
    last = _last_line(out)
    assert "ok at t=0.005 of 0.005" in last and "err_grad_vx=" in last
    assert "err_lap_vx=" in last and " s;" in last and "wall" in last
    # not a terminal: progress lines in the run's log (issue #41), one per step here (5 steps,
    # a line every 10 % of them rounds to every step), the last at 100 %
    prog = [ln for ln in (tmp_path / "ok" / "taichi_sph2.log").read_text().splitlines()
            if "progress: t = " in ln]
    assert len(prog) == 5 and "(100 %)" in prog[-1] and "steps/s, ETA" in prog[-1], prog


def test_diverged_run_exits_3_and_its_last_line_gives_t_fail_and_reason(tmp_path):
    out = _cli([*TINY, "output.diverge_threshold=1e-30", f"hydra.run.dir={tmp_path}/dv"],
               cwd=tmp_path)
    assert out.returncode == 3, out.stderr[-2000:]
    last = _last_line(out)
    assert "diverged at t=0 of 0.005" in last and "above 1e-30" in last and "wall" in last
    res = json.loads((tmp_path / "dv" / "result.json").read_text())
    assert res["status"] == "diverged"


@pytest.mark.slow
def test_sweep_runs_every_job_prints_a_summary_and_exits_1(tmp_path):
    out = _cli(["-m", *TINY, "scene=static_disorder", "scene.n=12", "kernel.h_over_dx=0.5,1.2",
                f"hydra.sweep.dir={tmp_path}/sw"], cwd=tmp_path)
    assert out.returncode == 1, out.stderr[-2000:]
    assert "sweep: 2 runs: 1 invalid, 1 ok" in out.stdout
    assert "invalid: " in out.stdout and "kernel.h_over_dx" in out.stdout
    assert json.loads((tmp_path / "sw" / "1" / "result.json").read_text())["status"] == "ok"
    assert not (tmp_path / "sw" / "0").exists()


@pytest.mark.slow
def test_interrupted_run_exits_130_and_keeps_its_rows(tmp_path):
    import signal
    import time

    env = {**os.environ, "TI_SKIP_VERSION_CHECK": "ON", "ENABLE_TAICHI_HEADER_PRINT": "0"}
    d = tmp_path / "int"
    p = subprocess.Popen([sys.executable, "-m", "taichi_sph2", "scene.t_end=1",
                          f"hydra.run.dir={d}"], cwd=tmp_path, env=env, text=True,
                         stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
    t0 = time.time()
    while not ((d / "metrics.csv").exists() and len((d / "metrics.csv").read_text().splitlines()) > 2):
        assert p.poll() is None and time.time() - t0 < 300
        time.sleep(0.2)
    p.send_signal(signal.SIGINT)
    out, _ = p.communicate(timeout=300)
    assert p.returncode == 130, out[-2000:]
    assert json.loads((d / "result.json").read_text())["status"] == "interrupted"
    assert "interrupted at t=" in out.strip().splitlines()[-1]


def test_run_refuses_a_directory_that_holds_a_run(tmp_path):
    (tmp_path / "result.json").write_text("{}")
    with pytest.raises(ValueError, match="already holds a run"):
        build_run(compose_cfg(TINY), tmp_path)
    assert (tmp_path / "result.json").read_text() == "{}"


# -- progress (item 7) -----------------------------------------------------------------------

def test_progress_shows_time_rate_error_and_eta_only_when_enabled():
    from rich.console import Console

    from taichi_sph2.io.progress import RunProgress

    for enabled in (True, False):
        buf = io.StringIO()
        bar = RunProgress(enabled, console=Console(file=buf, force_terminal=True, width=150))
        bar.start({"n_steps": 10, "dt": 0.1})
        bar.row({"t": 0.0, "err_grad_vx": 0.0123})
        bar.step(4, 0.4)
        bar.close()
        text = buf.getvalue()
        if enabled:
            assert "t = 0.4 / 1" in text and "steps/s" in text
            assert "err_grad_vx=0.0123" in text and "ETA" in text
        else:
            assert text == ""


# -- reused run directories and out-of-process sweeps (Hydra callbacks) ------------------------

@pytest.mark.slow   # default tier under 3 min on the 2-core machine (tiering of 2026-12-22)
def test_reused_run_dir_keeps_its_hydra_files_and_exits_2(tmp_path):
    d = tmp_path / "old"
    assert _cli([*TINY, f"hydra.run.dir={d}"], cwd=tmp_path).returncode == 0
    before = {p.name: p.read_bytes() for p in (d / ".hydra").iterdir()}
    out = _cli([*TINY, "scene.t_end=0.003", f"hydra.run.dir={d}"], cwd=tmp_path)
    assert out.returncode == 2, out.stderr[-2000:]
    assert out.stderr.strip().splitlines()[-1].startswith("error: hydra.run.dir=")
    assert {p.name: p.read_bytes() for p in (d / ".hydra").iterdir()} == before


@pytest.mark.parametrize("old_sweep", [True, False])
def test_reused_sweep_dir_keeps_its_files_and_exits_2(tmp_path, old_sweep):
    d = tmp_path / "sw"
    (d / "0" / ".hydra").mkdir(parents=True)
    (d / "0" / ".hydra" / "config.yaml").write_text("old: 1\n")
    (d / "0" / "result.json").write_text("{}")
    if old_sweep:
        (d / "multirun.yaml").write_text("old\n")
    out = _cli(["-m", *TINY, "output.diverge_threshold=1e3,1e-30", f"hydra.sweep.dir={d}"],
               cwd=tmp_path)
    assert out.returncode == 2, out.stderr[-2000:]
    assert "error: hydra.sweep.dir=" in out.stderr
    assert sorted(p.name for p in d.iterdir()) == (["0", "multirun.yaml"] if old_sweep else ["0"])
    assert not old_sweep or (d / "multirun.yaml").read_text() == "old\n"
    assert sorted(p.name for p in (d / "0").rglob("*")) == [".hydra", "config.yaml", "result.json"]
    assert (d / "0" / ".hydra" / "config.yaml").read_text() == "old: 1\n"


@pytest.mark.slow   # default tier under 3 min on the 2-core machine (tiering of 2026-12-20)
def test_joblib_sweep_prints_the_summary_and_exits_1(tmp_path):
    d = tmp_path / "jl"
    out = _cli(["-m", *TINY, "launcher=joblib", "output.diverge_threshold=1e3,1e-30",
                "scene.dx=0.125,0", f"hydra.sweep.dir={d}"], cwd=tmp_path)
    assert out.returncode == 1, out.stderr[-2000:]
    lines = out.stdout.splitlines()
    assert "sweep: 4 runs: 1 diverged, 2 invalid, 1 ok" in lines, out.stdout
    assert sum(ln.startswith("  diverged at t=0 of 0.005") for ln in lines) == 1
    assert sum(ln.startswith("  invalid: job ") and "scene.dx=0)" in ln for ln in lines) == 2
    assert out.stdout.count("sweep: ") == 1 and "  ok at" not in out.stdout
    assert json.loads((d / "2" / "result.json").read_text())["status"] == "diverged"


@pytest.mark.slow   # default tier under 3 min on the 2-core machine (tiering of 2026-12-22)
def test_runs_started_at_once_get_directories_of_their_own(tmp_path):
    """runs/<study>/<time> named two runs started in the same second alike: one died with
    FileExistsError and the other overwrote its result.json (of three, two exited 2). The
    name now ends in the process's own id: each run ends ok in a directory of its own."""
    env = {**os.environ, "TI_SKIP_VERSION_CHECK": "ON", "ENABLE_TAICHI_HEADER_PRINT": "0"}
    procs = [subprocess.Popen([sys.executable, "-m", "taichi_sph2", *TINY,
                               "output.snapshots=false"], cwd=tmp_path, env=env, text=True,
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE) for _ in range(3)]
    outs = [p.communicate(timeout=600) for p in procs]
    assert [p.returncode for p in procs] == [0, 0, 0], [e[-2000:] for _, e in outs]
    dirs = sorted((tmp_path / "runs" / "taylor_green").iterdir())
    assert len(dirs) == 3, dirs
    for d in dirs:
        assert json.loads((d / "result.json").read_text())["status"] == "ok"
        assert len(pd.read_csv(d / "metrics.csv")) == 6
        assert (d / ".hydra" / "overrides.yaml").exists() and not (d / ".lock").exists()
        assert d.name[:19].count("-") == 4 and d.name[10] == "_"  # the time stays readable


def test_output_format_check_takes_the_raw_value():
    """``output.format=5`` reached ``list(5)``: a TypeError traceback, exit 1, a run directory
    left behind. The check takes the config's raw value: a number, a mapping or an empty list
    is a ValueError naming output.format and the allowed values, as an unknown name is."""
    from taichi_sph2.io.snapshots import SnapshotWriter

    for bad in (5, 2.5, None, {"a": 1}, [], ["vtk"], ["npz", 3]):
        with pytest.raises(ValueError, match=r"output\.format.*\['npz', 'vtu', 'xdmf'\]"):
            SnapshotWriter.check(bad)
    for good in ("npz", "vtu", ["npz", "vtu"], ("vtu",)):
        SnapshotWriter.check(good)


def test_run_dir_lock_is_reentrant_removed_at_the_end_and_spares_lockless_file_systems(
        tmp_path, monkeypatch, caplog):
    """The writer lock (taichi_sph2/io/lock.py): taken once per process and directory (the
    CLI's guard and the job both ask), its file removed when released; a file system without
    flock (ENOSYS: a Lustre mounted without it) runs unlocked with one warning rather than
    refusing every run."""
    import fcntl
    import logging

    from taichi_sph2.io import lock

    d = tmp_path / "a" / "run"
    assert lock.acquire(d) and not lock.acquire(d)
    assert (d / ".lock").read_text().strip() == str(os.getpid())
    lock.release(d)
    assert not (d / ".lock").exists() and sorted(tmp_path.rglob("*")) == [tmp_path / "a", d]

    def no_locks(fd, op):
        raise OSError(errno.ENOSYS, os.strerror(errno.ENOSYS))

    monkeypatch.setattr(fcntl, "flock", no_locks)
    with caplog.at_level(logging.WARNING, logger="taichi_sph2"):
        assert lock.acquire(d) and not lock.acquire(d)
    assert len(caplog.records) == 1 and "no file locks" in caplog.records[0].getMessage()
    lock.release(d)
    assert not (d / ".lock").exists()


def test_progress_lines_every_tenth_of_the_steps_from_a_restart_on(caplog):
    """``log`` mode (io/progress.py): a line at every 10 % of the run's steps and at its last,
    counted from the step a restart starts at; nothing in ``off`` mode."""
    import logging

    from taichi_sph2.io.progress import RunProgress

    def lines(mode, first):
        caplog.clear()
        bar = RunProgress(mode)
        bar.start({"n_steps": 40, "dt": 0.025})
        with caplog.at_level(logging.INFO, logger="taichi_sph2"):
            for step in range(first, 41):
                bar.step(step, step * 0.025)
        return [r.getMessage() for r in caplog.records if "progress:" in r.getMessage()]

    got = lines("log", 0)
    assert [g.split("(")[1].split(")")[0] for g in got] == [f"{k} %" for k in range(10, 101, 10)]
    assert got[0].startswith("progress: t = 0.1 / 1 (10 %)")
    assert len(lines("log", 20)) == 5 and lines("off", 0) == []
    with pytest.raises(ValueError, match="progress mode"):
        RunProgress("loud")
