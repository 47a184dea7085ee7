"""A job: one validated run, its signals, its writer and its last log line. ``execute``
runs it and writes metrics.csv, snapshots, checkpoints, pipeline.json and result.json
(docs/index.md §3; a restart: docs/metrics.md, "Checkpoint and restart")."""

import json
import logging
import signal
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

from omegaconf import DictConfig, OmegaConf

from taichi_sph2.io.objective import Objective


STATUSES = ("ok", "failed", "diverged", "interrupted")


@dataclass
class Job:
    cfg: DictConfig
    out_dir: Path
    spec: object
    runtime_cfg: object
    progress: str = "off"  # bar (a terminal), log (progress lines in the log) or off (io/progress.py)
    status: str | None = None  # set by execute: one of STATUSES
    line: str = ""  # the run's last log line (status, t reached, reason, errors, wall time)
    restart: Path | None = None  # the checkpoint this job continues from (None: a fresh run)
    objective: Objective = field(default_factory=Objective)  # what execute returns

    def execute(self) -> float:
        """Run, write metrics.csv, snapshots and result.json; never raise for a failed run.

        A write error (e.g. ENOSPC) stops the run as ``failed`` with the error as the reason;
        if even result.json cannot be written, a shorter one is tried, then stderr. The run
        holds its directory's writer lock throughout (:mod:`taichi_sph2.io.lock`; the CLI
        takes it before Hydra's first file): a directory another process is writing raises
        :class:`~taichi_sph2.io.lock.InUse` (a ``ValueError``) before anything is written."""
        from taichi_sph2.io import lock

        took = lock.acquire(self.out_dir)
        try:
            return self._execute()
        finally:
            if took:
                lock.release(self.out_dir)

    def _execute(self) -> float:
        from taichi_sph2 import __version__, runtime
        from taichi_sph2.io import checkpoint
        from taichi_sph2.io.progress import RunProgress
        from taichi_sph2.io.writer import RunWriter, git_commit
        from taichi_sph2.simulation.runner import run

        restarts = _restarts_of(self)
        self.spec.resume = self.restart
        resume_step = checkpoint.load(self.restart)[1]["step"] if self.restart else None
        config = OmegaConf.to_container(self.cfg, resolve=True)
        stop = {"stop": False, "chain": None}

        def handler(signum, frame):
            stop["stop"] = True
            if signum not in (signal.SIGINT, signal.SIGTERM):
                stop["chain"] = signum

        # SIGUSR1/2 only where a launcher handles them (submitit: timeout or preemption, it
        # requeues the job): stop at a checkpoint, then hand the signal on (below)
        sigs = [signal.SIGINT, signal.SIGTERM] + [
            s for s in (signal.SIGUSR1, signal.SIGUSR2) if callable(signal.getsignal(s))]
        old = {s: signal.signal(s, handler) for s in sigs}
        writer = RunWriter(self.out_dir, self.spec.format, self.spec.scene_class.dim,
                           resume_step=resume_step)
        if resume_step is not None:
            checkpoint.drop_after(self.out_dir, resume_step)
        bar = RunProgress(self.progress)
        t0 = time.perf_counter()
        last: dict = {}
        started: dict = {}
        now = {"t": 0.0}

        def on_row(r):
            writer.row(r)
            last.update(r)
            bar.row(r)

        def on_step(step, t):
            now["t"] = t
            bar.step(step, t)

        def on_start(i):
            started.update(i)
            writer.log_start(i)
            bar.start(i)

        # the code that runs is the code at the start: a commit made during a long run must not
        # be recorded as its source (result.json and checkpoints alike)
        commit = git_commit()

        def on_checkpoint(step, t, reason, arrays, dt):
            checkpoint.write(self.out_dir, step, arrays, {
                "t": t, "dt": dt, "reason": reason, "config": config, "version": __version__,
                "git_commit": commit, "rng": None, "restarts": len(restarts)})

        try:
            runtime.init(self.runtime_cfg)
            status, info = run(self.spec, on_row=on_row, on_snapshot=writer.snapshot,
                               should_stop=lambda: stop["stop"], on_start=on_start,
                               on_step=on_step, on_file=writer.file,
                               on_checkpoint=on_checkpoint if self.spec.checkpoint_every
                               is not None else None)
        except Exception as exc:  # recorded, not propagated: a sweep goes on
            status, info = "failed", {**started, "t_fail": now["t"],
                                      "reason": f"{type(exc).__name__}: {exc}"}
        finally:
            bar.close()
            for s, h in old.items():
                signal.signal(s, h)
            writer.close()
        wall = time.perf_counter() - t0
        try:
            payload = {
                "status": status, "info": info, "wall_s": wall, "config": config,
                "versions": runtime.versions(), "git_commit": commit,
                "summary": last,
            }
            if restarts:
                payload.update(restarts=restarts, n_restarts=len(restarts))
            writer.result(payload)
        except OSError as exc:  # full disk: a short result naming both failures
            if status == "ok":
                info = {**info, "t_fail": now["t"]}
            status = "failed"
            info = {k: info[k] for k in ("t_fail", "t_stop", "reason") if k in info}
            info["reason"] = "; ".join(filter(None, [info.get("reason"),
                                                      f"writing result.json: {exc}"]))
            try:
                writer.result({"status": status, "info": info, "wall_s": wall})
            except OSError as exc2:
                sys.stderr.write(f"error: cannot write {self.out_dir / 'result.json'}: {exc2}; "
                                 f"status {status}: {info['reason']}\n")
        self.status = status
        self.line = _last_line(status, info, started, last, wall, self.out_dir, writer.rows)
        logging.getLogger("taichi_sph2").log(
            logging.INFO if status == "ok" else logging.WARNING, "%s", self.line)
        if stop["chain"] is not None:  # the launcher's own handler (submitit requeues, exits)
            old[stop["chain"]](stop["chain"], None)
        return self.objective(status, _metrics_rows(self.out_dir / "metrics.csv"))


def _metrics_rows(path: Path) -> list[dict]:
    """The numeric columns of every metrics row written (a restarted run's earlier rows too)."""
    import csv

    def num(v):
        try:
            return float(v)
        except ValueError:
            return None

    if not path.exists():
        return []
    with open(path, newline="") as fh:
        return [{k: num(v) for k, v in r.items() if v not in (None, "")}
                for r in csv.DictReader(fh)]


def _restarts_of(job) -> list[dict]:
    """The run's restarts so far (result.json's ``restarts``) and this one: from which
    checkpoint, step and t, and the previous attempt's status, reason and wall time."""
    if job.restart is None:
        return []
    try:
        prev = json.loads((Path(job.out_dir) / "result.json").read_text())
    except (OSError, ValueError):
        prev = {}
    from taichi_sph2.io.checkpoint import load

    meta = load(job.restart)[1]
    info = prev.get("info", {})
    return [*prev.get("restarts", []), {
        "checkpoint": str(job.restart), "step": meta["step"], "t": meta["t"],
        "previous_status": prev.get("status"), "previous_wall_s": prev.get("wall_s"),
        "previous_reason": info.get("reason"), "time": time.strftime("%Y-%m-%dT%H:%M:%S")}]



def _last_line(status, info, started, last, wall, out_dir, rows) -> str:
    """``STATUS at t=T of T_END: REASON; err_grad_vx=..., err_lap_vx=...; wall W s; DIR (R
    metrics rows)``: everything needed to triage a run from its final log line."""
    t_end = started.get("n_steps", 0) * started.get("dt", 0.0)
    t = info.get("t_fail", info.get("t_stop", last.get("t", t_end if status == "ok" else 0.0)))
    head = f"{status} at t={t:.6g} of {t_end:.6g}"
    reason = " ".join(str(info.get("reason", "")).split())
    errs = ", ".join(f"{k}={last[k]:.4g}" if isinstance(last[k], (int, float)) else
                     f"{k}={last[k]}" for k in ("err_grad_vx", "err_lap_vx", "err_u") if k in last)
    parts = [head + (f": {reason}" if reason else ""), errs, f"wall {wall:.1f} s",
             f"{out_dir} ({rows} metrics rows)"]
    return "; ".join(p for p in parts if p)


# -- a run from a config ----------------------------------------------------------------------
def build_run(cfg: DictConfig, out_dir: Path, dir_key: str = "out_dir"):
    """Validate ``cfg`` and refuse a directory that already holds a run (never overwrite),
    unless ``restart`` names a checkpoint of that run that ``cfg`` may continue."""
    from taichi_sph2.config.build import build_spec

    spec, rt = build_spec(cfg)
    obj = spec.objective
    ck = _restart(cfg, Path(out_dir), spec)
    if ck is None:
        for name in ("result.json", "metrics.csv", "pipeline.json"):
            if (Path(out_dir) / name).exists():
                raise ValueError(f"{dir_key}={out_dir} already holds a run ({name}): "
                                 "choose a new directory")
    return Job(cfg, out_dir, spec, rt, restart=ck, objective=obj)


def _restart(cfg: DictConfig, out_dir: Path, spec):
    """The checkpoint ``restart`` names (None: a fresh run), checked against ``cfg``: same
    package version, same config but scene.t_end and output.* (docs/metrics.md, "Checkpoint
    and restart"), in its own run directory."""
    import os

    from taichi_sph2 import __version__
    from taichi_sph2.io import checkpoint

    restart = cfg.get("restart")
    ck = checkpoint.resolve(restart, out_dir)
    if ck is None:
        return None
    if os.path.abspath(checkpoint.run_dir_of(ck)) != os.path.abspath(out_dir):
        raise ValueError(f"restart={restart}: continues in the checkpoint's run directory "
                         f"{checkpoint.run_dir_of(ck)}, not {out_dir}")
    try:
        meta = checkpoint.load(ck)[1]
    except (OSError, ValueError, KeyError) as exc:
        raise ValueError(f"restart={restart}: {ck} is not a readable checkpoint ({exc})") from exc
    checkpoint.check(ck, meta, OmegaConf.to_container(cfg, resolve=True), __version__,
                     float(spec.scene_params["t_end"]))
    return Path(os.path.abspath(ck))
