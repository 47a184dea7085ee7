"""Checkpoint and restart (issue #16): a run interrupted and restarted gives the rows of an
uninterrupted run byte for byte (timing columns aside), a restart may change only t_end and
output settings, metrics.csv never holds a step twice; snapshot formats and cadence."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from helpers import compose_cfg, run_job
from taichi_sph2.config.build import build_spec
from taichi_sph2.job import build_run

SMALL = ["scene=taylor_green", "scene.dx=0.125"]  # 256 particles, dynamic ISPH, dt = 1e-3 s
TINY = ["debug=tiny"]


def _cli(args, cwd):
    env = {**os.environ, "TI_SKIP_VERSION_CHECK": "ON", "ENABLE_TAICHI_HEADER_PRINT": "0"}
    return subprocess.run([sys.executable, "-m", "taichi_sph2", *args], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=600)


def _rows(d: Path) -> list[str]:
    """metrics.csv lines without the timing columns (wall_*), as written."""
    lines = (d / "metrics.csv").read_text().splitlines()
    head = lines[0].split(",")
    keep = [i for i, c in enumerate(head) if not c.startswith("wall_")]
    return [",".join(ln.split(",")[i] for i in keep) for ln in lines]


def _steps(d: Path) -> list[int]:
    import pandas as pd

    return pd.read_csv(d / "metrics.csv")["step"].tolist()


@pytest.mark.parametrize("reg", [pytest.param("none", marks=pytest.mark.slow),
                                 pytest.param("adaptive", marks=pytest.mark.slow)])
def test_interrupted_and_restarted_run_matches_an_uninterrupted_one(tmp_path, reg):
    """t_end = 0.1 s with its end checkpoint, restarted to 0.2 s == a run to 0.2 s; for the
    stateful adaptive (Kalman) policy this needs its covariance and means, for both the PPE
    warm start (p^{n-1})."""
    full, part = tmp_path / "full", tmp_path / "part"
    res, _ = run_job(full, [*SMALL, f"regularizer={reg}", "scene.t_end=0.2"])
    assert res["status"] == "ok"
    ck = [*SMALL, f"regularizer={reg}", "output.checkpoint_every=0.05"]
    assert run_job(part, [*ck, "scene.t_end=0.1"])[0]["status"] == "ok"
    res, _ = run_job(part, [*ck, "scene.t_end=0.2", f"restart={part}"])
    assert res["status"] == "ok"
    assert _rows(part) == _rows(full)
    steps = _steps(part)
    assert steps == sorted(set(steps)) and steps[-1] == 200
    assert res["n_restarts"] == 1
    (r,) = res["restarts"]
    assert r["step"] == 100 and r["previous_status"] == "ok"
    assert Path(r["checkpoint"]) == part / "checkpoints" / "step_00000100.npz"


def test_restart_from_an_older_checkpoint_drops_later_rows_and_keeps_two(tmp_path):
    """restart=<file> from step 2 of 5: rows 2.. are rewritten once (no duplicate step); a
    second restart is counted; only the last two checkpoints stay, other files are kept."""
    ref, d = tmp_path / "ref", tmp_path / "run"
    run_job(ref, TINY)
    ck = [*TINY, "output.checkpoint_every=0.001"]
    run_job(d, ck)
    (d / "checkpoints" / "notes.txt").write_text("mine")
    names = sorted(p.name for p in (d / "checkpoints").glob("*.npz"))
    assert names == ["step_00000004.npz", "step_00000005.npz"]  # every step, last two kept
    res, _ = run_job(d, [*ck, f"restart={d / 'checkpoints' / 'step_00000004.npz'}"])
    assert res["status"] == "ok" and res["n_restarts"] == 1
    res, _ = run_job(d, [*ck, "scene.t_end=0.006", "restart=auto"])
    assert res["status"] == "ok" and res["n_restarts"] == 2
    assert _steps(d) == list(range(7))
    assert _rows(d)[:6] == _rows(ref)[:6]
    assert (d / "checkpoints" / "notes.txt").read_text() == "mine"


def test_restart_auto_starts_fresh_without_a_checkpoint(tmp_path):
    res, m = run_job(tmp_path / "run", [*TINY, "restart=auto"])
    assert res["status"] == "ok" and "restarts" not in res and len(m) == 6


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory):
    d = tmp_path_factory.mktemp("restart") / "run"
    run_job(d, [*TINY, "output.checkpoint_every=0.002"])
    return d


@pytest.mark.parametrize("override,key", [("regularizer=fixed", r"regularizer\._target_"),
                                          ("kernel=cubic_spline", r"kernel\._target_"),
                                          ("scene.nu=0.01", r"scene\..*nu")])
def test_restart_with_another_config_is_refused(tiny_run, override, key):
    with pytest.raises(ValueError, match=rf"{key}=.* differs from the checkpoint's"):
        build_run(compose_cfg([*TINY, override, f"restart={tiny_run}"]), tiny_run)


def test_restart_of_another_version_or_into_another_directory_is_refused(tiny_run, tmp_path,
                                                                         monkeypatch):
    with pytest.raises(ValueError, match="continues in the checkpoint's run directory"):
        build_run(compose_cfg([*TINY, f"restart={tiny_run}"]), tmp_path)
    import taichi_sph2

    monkeypatch.setattr(taichi_sph2, "__version__", "9.9.9")
    with pytest.raises(ValueError, match="this is 9.9.9"):
        build_run(compose_cfg([*TINY, f"restart={tiny_run}"]), tiny_run)


def test_restart_before_the_checkpoint_or_off_its_steps_is_refused(tiny_run):
    for t_end in ("0.003", "0.0065"):  # checkpoint at step 5 (t = 0.005), dt = 1e-3
        with pytest.raises(ValueError, match="scene.t_end="):
            build_run(compose_cfg([*TINY, f"scene.t_end={t_end}", f"restart={tiny_run}"]),
                      tiny_run)


@pytest.mark.slow   # default tier under 3 min on the 2-core machine (tiering of 2026-12-22)
def test_refused_restart_exits_2_and_changes_nothing(tiny_run):
    before = {p: p.read_bytes() for p in tiny_run.rglob("*") if p.is_file()}
    out = _cli([*TINY, "regularizer=fixed", f"restart={tiny_run}"], tiny_run.parent)
    assert out.returncode == 2, out.stderr[-2000:]
    assert "regularizer._target_='taichi_sph2.regularizers.fixed." in out.stderr
    assert "differs from the checkpoint's" in out.stderr
    assert {p: p.read_bytes() for p in tiny_run.rglob("*") if p.is_file()} == before
    out = _cli([*TINY, f"restart={tiny_run.parent / 'nothing'}"], tiny_run.parent)
    assert out.returncode == 2 and "no checkpoint there" in out.stderr


def test_output_settings_are_checked_before_any_work(tmp_path):
    for bad, msg in [("output.format=[npz,vtk]", "output.format"),
                     ("output.checkpoint_every=0", "output.checkpoint_every"),
                     ("output.snapshot_every=-1", "output.snapshot_every")]:
        with pytest.raises(ValueError, match=msg):
            build_spec(compose_cfg([*TINY, bad]))
    assert build_spec(compose_cfg([*TINY, "output.format=vtu"]))[0].format == ("vtu",)


def test_snapshot_every_adds_snapshots_and_leaves_the_rows(tmp_path):
    ref, d = tmp_path / "ref", tmp_path / "run"
    run_job(ref, TINY)
    run_job(d, [*TINY, "output.snapshot_every=0.004"])
    names = sorted(p.name for p in (d / "snapshots").glob("*.npz"))
    assert names == ["t_0.0000.npz", "t_0.0020.npz", "t_0.0040.npz", "t_0.0050.npz"]
    assert _rows(d) == _rows(ref)


@pytest.mark.slow   # default tier under 3 min on the 2-core machine (tiering of 2026-12-22)
def test_cli_writes_vtu_and_a_pvd_that_meshio_reads(tmp_path):
    """``python -m taichi_sph2 debug=tiny output.format=[npz,vtu]`` (the issue's check)."""
    import xml.etree.ElementTree as ET

    import meshio

    d = tmp_path / "run"
    out = _cli([*TINY, "output.format=[npz,vtu]", f"hydra.run.dir={d}"], tmp_path)
    assert out.returncode == 0, out.stderr[-2000:]
    pvd = d / "snapshots" / "particles.pvd"
    sets = list(ET.parse(pvd).getroot().iter("DataSet"))
    assert [float(s.get("timestep")) for s in sets] == pytest.approx([0.002, 0.005])
    for s in sets:
        mesh = meshio.read(pvd.parent / s.get("file"))
        assert len(mesh.points) == 256
        for name in ("u", "p", "V", "lam", "cond", "dH", "flags", "ids", "kind",
                     "e_grad", "e_lap"):
            assert len(mesh.point_data[name]) == 256, name
        npz = np.load(d / "snapshots" / f"t_{float(s.get('timestep')):.4f}.npz")
        np.testing.assert_array_equal(mesh.point_data["p"], npz["p"])
        np.testing.assert_array_equal(mesh.points[:, :2], npz["x"])


@pytest.mark.slow
def test_sigint_checkpoint_restarts_to_the_uninterrupted_rows(tmp_path):
    """A real SIGINT: exit 130 with a checkpoint at the step it stopped; ``restart=DIR``
    continues in the same directory to the rows of an uninterrupted run."""
    full, d = tmp_path / "full", tmp_path / "int"
    args = [*SMALL, "regularizer=adaptive", "scene.t_end=0.2"]
    assert _cli([*args, f"hydra.run.dir={full}"], tmp_path).returncode == 0
    env = {**os.environ, "TI_SKIP_VERSION_CHECK": "ON", "ENABLE_TAICHI_HEADER_PRINT": "0"}
    p = subprocess.Popen([sys.executable, "-m", "taichi_sph2", *args,
                          "output.checkpoint_every=1", f"hydra.run.dir={d}"], cwd=tmp_path,
                         env=env, text=True, stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
    t0 = time.time()
    m = d / "metrics.csv"
    while not (m.exists() and len(m.read_text().splitlines()) > 4):
        assert p.poll() is None and time.time() - t0 < 300
        time.sleep(0.05)
    p.send_signal(signal.SIGINT)
    out, _ = p.communicate(timeout=300)
    assert p.returncode == 130, out[-2000:]
    (ck,) = (d / "checkpoints").glob("step_*.npz")  # checkpoint_every=1 s: the interrupt's
    meta = json.loads(ck.with_suffix(".json").read_text())
    assert meta["reason"] == "interrupt" and 0 < meta["step"] < 200
    out = _cli([*args, "output.checkpoint_every=1", f"restart={d}"], tmp_path)
    assert out.returncode == 0, out.stderr[-2000:]
    res = json.loads((d / "result.json").read_text())
    assert res["restarts"][0]["previous_status"] == "interrupted"
    assert _rows(d) == _rows(full)
    assert len(list((d / ".hydra").glob("restart_*/config.yaml"))) == 1


def test_launcher_signal_stops_at_a_checkpoint_then_reaches_the_launcher(tmp_path, monkeypatch):
    """submitit's timeout/preemption signal (SIGUSR2, or USR1): the run stops at a
    checkpoint, writes result.json, then the launcher's handler runs (it requeues the job).
    The signal comes at the run's 10th step (a timer raced the job's setup on a loaded
    machine: the signal came before the run's handler was in place and the run went on)."""
    from taichi_sph2.simulation import runner

    calls = []
    real = runner.run

    def run(spec, **kw):
        inner = kw.get("on_step")

        def on_step(step, t):
            if step == 10:
                os.kill(os.getpid(), signal.SIGUSR2)
            if inner:
                inner(step, t)
        return real(spec, **{**kw, "on_step": on_step})

    monkeypatch.setattr(runner, "run", run)
    old = signal.signal(signal.SIGUSR2, lambda s, f: calls.append(s))
    try:
        res, _ = run_job(tmp_path, ["scene=taylor_green_kinematic", "scene.dx=0.125",
                                    "scene.t_end=2", "output.checkpoint_every=10"])
    finally:
        signal.signal(signal.SIGUSR2, old)
    assert calls == [signal.SIGUSR2]
    assert res["status"] == "interrupted"
    (ck,) = (tmp_path / "checkpoints").glob("step_*.json")
    assert json.loads(ck.read_text())["reason"] == "interrupt"


@pytest.mark.slow   # default tier under 3 min on the 2-core machine (tiering of 2026-12-22)
def test_restart_supersedes_later_checkpoints(tmp_path, monkeypatch):
    """A restart from step 4 that is stopped at once leaves step 4 the latest checkpoint
    (not the old step 5, past the rows it dropped): restart=auto then ends like the reference."""
    from taichi_sph2.simulation import runner

    ref, d = tmp_path / "ref", tmp_path / "run"
    run_job(ref, TINY)
    ck = [*TINY, "output.checkpoint_every=0.001"]
    run_job(d, ck)
    real = runner.run
    with monkeypatch.context() as m:
        m.setattr(runner, "run",
                  lambda spec, **kw: real(spec, **{**kw, "should_stop": lambda: True}))
        res, _ = run_job(d, [*ck, f"restart={d / 'checkpoints' / 'step_00000004.npz'}"])
    assert res["status"] == "interrupted"
    assert [p.name for p in (d / "checkpoints").glob("*.npz")] == ["step_00000004.npz"]
    assert _steps(d) == [0, 1, 2, 3]
    res, _ = run_job(d, [*ck, "restart=auto"])
    assert res["status"] == "ok" and res["n_restarts"] == 2
    assert _rows(d) == _rows(ref)


def test_slurm_launcher_requeues_from_the_last_checkpoint():
    """launcher=slurm: a timed-out job is requeued (max_num_timeout > 0) and continues from
    its directory's latest checkpoint (restart=auto, checkpoints on)."""
    pytest.importorskip("hydra_plugins.hydra_submitit_launcher")
    cfg = compose_cfg(["launcher=slurm"], hydra=True)
    assert cfg.restart == "auto" and cfg.output.checkpoint_every > 0
    assert cfg.hydra.launcher.max_num_timeout > 0
    assert build_spec(compose_cfg(["launcher=slurm"]))[0].checkpoint_every == 0.1


def test_restart_with_shifting_and_reorder_matches(tmp_path):
    """Effects' own state: the reorder count (a metrics column) and the particle order; the
    shifted scene takes a second layout per step."""
    args = ["scene=taylor_green_shifted", *TINY, "scheme/reorder=cells", "scheme.reorder.every=2"]
    full, part = tmp_path / "full", tmp_path / "part"
    run_job(full, args)
    ck = [*args, "output.checkpoint_every=0.001"]
    run_job(part, [*ck, "scene.t_end=0.003"])
    res, m = run_job(part, [*ck, f"restart={part}"])
    assert res["status"] == "ok" and m["n_reorders"].iloc[-1] > 0
    assert _rows(part) == _rows(full)


@pytest.mark.slow
@pytest.mark.parametrize("support", ["deformation", "layout"])
def test_restart_of_a_framed_support_matches(tmp_path, support):
    """A framed support's state (the deformation gradient F, the layout's frames) is in the
    checkpoint: interrupted and restarted == uninterrupted; reordered particles carry their
    frames along."""
    args = [*TINY, f"scheme/support={support}", "scheme/reorder=cells", "scheme.reorder.every=2"]
    full, part = tmp_path / "full", tmp_path / "part"
    assert run_job(full, args)[0]["status"] == "ok"
    ck = [*args, "output.checkpoint_every=0.001"]
    run_job(part, [*ck, "scene.t_end=0.003"])
    res, m = run_job(part, [*ck, f"restart={part}"])
    assert res["status"] == "ok" and m["n_reorders"].iloc[-1] > 0
    assert _rows(part) == _rows(full)


# -- damaged checkpoints, a second writer, a restart's own overrides --------------------------

def _files(d: Path) -> dict:
    return {p: p.read_bytes() for p in sorted(d.rglob("*")) if p.is_file()}


def _damage(path: Path, how: str) -> None:
    data = path.read_bytes()
    if how == "cut":  # a copy or a write cut short: no zip directory at the end
        path.write_bytes(data[: len(data) // 2])
    elif how == "corrupt":  # bytes flipped in the middle of an array: its CRC fails
        mid = len(data) // 2
        path.write_bytes(data[:mid] + bytes(b ^ 0xFF for b in data[mid:mid + 64])
                         + data[mid + 64:])
    elif how == "empty":
        path.write_bytes(b"")
    else:  # "no_meta": a readable zip that is not one of ours
        np.savez(path, x=np.zeros(3))


@pytest.mark.parametrize("how", ["cut", "corrupt", "empty", "no_meta"])
def test_resolve_passes_over_a_damaged_checkpoint_with_one_warning(tmp_path, caplog, how):
    """A damaged newest checkpoint (a run killed while writing, a full disk, a bad copy) made
    restart=<run dir> die in a BadZipFile traceback: resolve now falls back to the other kept
    checkpoint with exactly one warning naming the damaged file (build_run and the run-dir
    guard both resolve: the guard quietly); if neither is readable it raises ValueError
    naming both."""
    import logging

    from taichi_sph2.io import checkpoint

    meta = {"t": 0.0, "dt": 1e-3, "config": {}, "version": "x"}
    for step in (1, 2):
        checkpoint.write(tmp_path, step, {"state__x": np.arange(1000.0) * step},
                         {**meta, "t": step * 1e-3})
    ck1, ck2 = checkpoint.checkpoints(tmp_path)
    _damage(ck2, how)
    with caplog.at_level(logging.WARNING, logger="taichi_sph2"):
        assert checkpoint.resolve(str(tmp_path)) == ck1
        assert checkpoint.resolve("auto", tmp_path) == ck1
        assert checkpoint.resolve(str(ck2)) == ck1  # a named damaged file: the one before it
        assert checkpoint.resolve(str(tmp_path), warn=False) == ck1
    warnings = [r.getMessage() for r in caplog.records if r.levelno >= logging.WARNING]
    assert len(warnings) == 1 and str(ck2) in warnings[0] and "damaged" in warnings[0], warnings
    _damage(ck1, "cut")
    for restart in (str(tmp_path), "auto"):
        with pytest.raises(ValueError, match="no readable checkpoint") as err:
            checkpoint.resolve(restart, tmp_path)
        assert str(ck1) in str(err.value) and str(ck2) in str(err.value)
    with pytest.raises(ValueError, match="no readable checkpoint"):
        checkpoint.resolve(str(ck1))  # nothing older to fall back to


@pytest.mark.slow   # default tier under 3 min on the 2-core machine (tiering of 2026-12-22)
def test_restart_from_a_damaged_checkpoint_uses_the_other_or_exits_2(tmp_path):
    """The CLI end to end: a cut newest checkpoint: the restart continues from the other one
    (one warning in the run's log, the uninterrupted rows); both damaged: one ``error:`` line,
    exit 2, and nothing new in the run directory (no ``.hydra/restart_*``)."""
    ref, d = tmp_path / "ref", tmp_path / "run"
    ck = [*TINY, "output.checkpoint_every=0.001", "output.snapshots=false"]
    assert _cli([*TINY, "output.snapshots=false", f"hydra.run.dir={ref}"], tmp_path).returncode == 0
    assert _cli([*ck, f"hydra.run.dir={d}"], tmp_path).returncode == 0
    ck4, ck5 = sorted((d / "checkpoints").glob("step_*.npz"))
    _damage(ck5, "cut")
    out = _cli([*ck, f"restart={d}"], tmp_path)
    assert out.returncode == 0, out.stderr[-3000:]
    said = [ln for ln in (out.stdout + out.stderr).splitlines() if ck5.name in ln]
    assert len(said) == 1 and "damaged" in said[0], out.stdout + out.stderr
    logged = [ln for ln in (d / "taichi_sph2.log").read_text().splitlines() if ck5.name in ln]
    assert len(logged) == 1 and "WARNING" in logged[0]
    res = json.loads((d / "result.json").read_text())
    assert res["status"] == "ok" and res["restarts"][-1]["step"] == 4
    assert _rows(d) == _rows(ref)
    for p, how in zip(sorted((d / "checkpoints").glob("step_*.npz")), ("cut", "corrupt")):
        _damage(p, how)
    before = _files(d)
    out = _cli([*ck, f"restart={d}"], tmp_path)
    lines = out.stderr.splitlines()
    assert out.returncode == 2, out.stderr[-3000:]
    assert len(lines) == 1 and lines[0].startswith(f"error: restart={d}: no readable checkpoint")
    assert _files(d) == before


@pytest.mark.slow   # default tier under 3 min on the 2-core machine (tiering of 2026-12-22)
def test_diagnose_passes_over_a_damaged_checkpoint_or_exits_2(tmp_path, caplog):
    """``taichi-sph2-diagnose`` on a damaged checkpoint died in a BadZipFile traceback: it now
    diagnoses the run's newest readable checkpoint before it (one warning naming the damaged
    file) and exits 2 with one line, writing nothing, where there is none."""
    import logging

    import pandas as pd

    from taichi_sph2.diagnostics.command import main

    d = tmp_path / "run"
    run_job(d, [*TINY, "output.checkpoint_every=0.001"])
    ck4, ck5 = sorted((d / "checkpoints").glob("step_*.npz"))
    _damage(ck5, "corrupt")
    with caplog.at_level(logging.WARNING, logger="taichi_sph2"):
        assert main([str(ck5), "-o", str(tmp_path / "diag")]) == 0
    warnings = [r.getMessage() for r in caplog.records if r.levelno >= logging.WARNING]
    assert len(warnings) == 1 and ck5.name in warnings[0]
    df = pd.read_csv(tmp_path / "diag" / "diagnostics.csv")
    assert len(df) == 1 and df.t.iloc[0] == json.loads(ck4.with_suffix(".json").read_text())["t"]
    _damage(ck4, "cut")
    assert main([str(ck5), "-o", str(tmp_path / "none")]) == 2
    assert not (tmp_path / "none").exists()


@pytest.mark.slow   # default tier under 3 min on the 2-core machine (tiering of 2026-12-22)
def test_restart_into_a_run_that_is_writing_is_refused(tmp_path):
    """Two writers in one directory: a restart into a run that is still writing was
    accepted. The writer holds the directory's lock from before its first file to its end: a
    restart (or a second run pointed there) is refused with one line, exit 2, writing
    nothing; once the writer has ended a restart goes through (the lock went with it)."""
    d = tmp_path / "run"
    base = [*TINY, "output.snapshots=false"]
    assert _cli([*base, "output.checkpoint_every=0.005", f"hydra.run.dir={d}"],
                tmp_path).returncode == 0  # checkpoints at steps 4 and 5 (t_end = 0.005)
    env = {**os.environ, "TI_SKIP_VERSION_CHECK": "ON", "ENABLE_TAICHI_HEADER_PRINT": "0"}
    writer = subprocess.Popen(  # continues from step 5, no new checkpoint until it stops
        [sys.executable, "-m", "taichi_sph2", *base, "output.checkpoint_every=100",
         "scene.t_end=2", f"restart={d}"], cwd=tmp_path, env=env, text=True,
        stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
    try:
        m, t0 = d / "metrics.csv", time.time()
        while len(m.read_text().splitlines()) < 9:  # header + steps 0..7: it is writing
            assert writer.poll() is None and time.time() - t0 < 300
            time.sleep(0.05)
        before = sorted((d / ".hydra").iterdir())
        second = [_cli([*base, "scene.t_end=0.005", f"restart={d}"], tmp_path),  # 0 steps
                  _cli([*base, f"hydra.run.dir={d}"], tmp_path)]
        assert writer.poll() is None, "the writer ended before the second one was refused"
        for out in second:
            lines = out.stderr.splitlines()
            assert out.returncode == 2, out.stderr[-3000:]
            assert len(lines) == 1 and lines[0].startswith(f"error: hydra.run.dir={d}"), lines
        assert f"being written by process {writer.pid}" in second[0].stderr
        assert sorted((d / ".hydra").iterdir()) == before  # no .hydra/restart_* of theirs
    finally:
        writer.send_signal(signal.SIGINT)
        log, _ = writer.communicate(timeout=300)
    assert writer.returncode == 130, log[-3000:]
    assert not (d / ".lock").exists()
    stop = json.loads(sorted((d / "checkpoints").glob("step_*.json"))[-1].read_text())
    out = _cli([*base, f"scene.t_end={stop['step'] * 1e-3:.3f}", f"restart={d}"], tmp_path)
    assert out.returncode == 0, out.stderr[-3000:]
    assert json.loads((d / "result.json").read_text())["n_restarts"] == 2


@pytest.mark.slow   # default tier under 3 min on the 2-core machine (tiering of 2026-12-22)
def test_restart_keeps_the_runs_overrides_and_checkpoints(tmp_path):
    """``restart=<dir> scene.t_end=...`` alone: the restart composed the defaults (another
    scene size, no checkpoints) and was refused, or, with output.checkpoint_every not given
    again, wrote no more checkpoints. It now keeps the run's own overrides (its
    .hydra/overrides.yaml): same scene and regularizer, checkpoints at the same cadence, and
    the rows of an uninterrupted run; the new scene.t_end wins."""
    ref, d = tmp_path / "ref", tmp_path / "run"
    args = [*TINY, "regularizer=fixed", "output.snapshots=false"]
    assert _cli([*args, f"hydra.run.dir={ref}"], tmp_path).returncode == 0
    out = _cli([*args, "output.checkpoint_every=0.001", "scene.t_end=0.003",
                f"hydra.run.dir={d}"], tmp_path)
    assert out.returncode == 0, out.stderr[-3000:]
    first = json.loads((d / "result.json").read_text())["config"]
    out = _cli([f"restart={d}", "scene.t_end=0.005"], tmp_path)
    assert out.returncode == 0, out.stderr[-3000:]
    res = json.loads((d / "result.json").read_text())
    assert res["status"] == "ok" and res["n_restarts"] == 1
    cfg = res["config"]  # the run's own config (tiny scene, fixed regularizer, cadence) ...
    assert cfg["scene"]["dx"] == 0.125 and cfg["output"]["checkpoint_every"] == 0.001
    first["scene"]["t_end"], first["restart"] = 0.005, str(d)  # ... but the new t_end
    assert cfg == first
    assert sorted(p.name for p in (d / "checkpoints").glob("*.npz")) == [
        "step_00000004.npz", "step_00000005.npz"]
    assert _rows(d) == _rows(ref)


@pytest.mark.slow   # two command-line runs (about 15 s)
def test_a_refused_restart_of_a_run_with_overrides_writes_nothing(tmp_path):
    """Issue #42: a restart that keeps the run's own overrides and is then refused (a t_end
    that is not a whole number of steps, a scheme key that differs from the checkpoint's)
    appended "restart: the run's own overrides ..." to the run's log before the refusal. The
    line is now written only once the restart is valid: a refusal leaves every file as it was."""
    d = tmp_path / "run"
    out = _cli([*TINY, "regularizer=fixed", "output.checkpoint_every=0.001",
                f"hydra.run.dir={d}"], tmp_path)
    assert out.returncode == 0, out.stderr[-3000:]
    before = {p: p.read_bytes() for p in d.rglob("*") if p.is_file()}
    for bad in ("scene.t_end=0.0045", "scheme.projection.rtol=1e-6"):
        out = _cli([f"restart={d}", bad], tmp_path)
        assert out.returncode == 2, (bad, out.stderr[-2000:])
        assert len(out.stderr.splitlines()) == 1, out.stderr
        assert {p: p.read_bytes() for p in d.rglob("*") if p.is_file()} == before, bad
