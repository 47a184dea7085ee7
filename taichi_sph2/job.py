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
    progress: bool = False  # a rich progress bar on stderr (single runs on a terminal)
    status: str | None = None  # set by execute: one of STATUSES
    line: str = ""  # the run's last log line (status, t reached, reason, errors, wall time)
    restart: Path | None = None  # the checkpoint this job continues from (None: a fresh run)
    objective: Objective = field(default_factory=Objective)  # what execute returns

    def execute(self) -> float:
        """Run, write metrics.csv, snapshots and result.json; never raise for a failed run.

        A write error (e.g. ENOSPC) stops the run as ``failed`` with the error as the reason;
        if even result.json cannot be written, a shorter one is tried, then stderr."""
        from taichi_sph2 import __version__, runtime
        from taichi_sph2.io import checkpoint
        from taichi_sph2.io.progress import RunProgress
        from taichi_sph2.io.writer import RunWriter, git_commit
        from taichi_sph2.scenes.runner import run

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
