"""A job: one validated run, its signals, its writer and its last log line. ``execute``
runs it and writes metrics.csv, snapshots, pipeline.json and result.json (docs/index.md §3)."""

import logging
import signal
import sys
import time
from dataclasses import dataclass
from pathlib import Path

from omegaconf import DictConfig, OmegaConf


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

    def execute(self) -> float:
        """Run, write metrics.csv, snapshots and result.json; never raise for a failed run.

        A write error (e.g. ENOSPC) stops the run as ``failed`` with the error as the reason;
        if even result.json cannot be written, a shorter one is tried, then stderr."""
        from taichi_sph2 import runtime
        from taichi_sph2.io.progress import RunProgress
        from taichi_sph2.io.writer import RunWriter, git_commit
        from taichi_sph2.scenes.runner import run

        stop = {"stop": False}

        def handler(signum, frame):
            stop["stop"] = True

        old = {s: signal.signal(s, handler) for s in (signal.SIGINT, signal.SIGTERM)}
        writer = RunWriter(self.out_dir)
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

        try:
            runtime.init(self.runtime_cfg)
            status, info = run(self.spec, on_row=on_row, on_snapshot=writer.snapshot,
                               should_stop=lambda: stop["stop"], on_start=on_start,
                               on_step=on_step)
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
            writer.result({
                "status": status, "info": info, "wall_s": wall,
                "config": OmegaConf.to_container(self.cfg, resolve=True),
                "versions": runtime.versions(), "git_commit": git_commit(),
                "summary": last,
            })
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
        val = last.get("err_grad_vx", float("nan"))
        return float(val) if status == "ok" else float("nan")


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
