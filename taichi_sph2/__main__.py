"""``python -m taichi_sph2 [overrides]`` (or ``taichi-sph2``): the Hydra entry point.

Default: the paper's experiment, the dynamic ISPH Taylor-Green vortex with the unregularized
full inverse (docs/metrics.md), to t = 1 s, with the scheme the scene chooses (support frames,
the GMLS orthogonal projection, the order-8 hyperviscosity; docs/isph.md §1.4). Examples::

    python -m taichi_sph2 support=fixed projection=approximate hyperviscosity=none  # the paper's scheme
    python -m taichi_sph2 regularizer=adaptive                      # the automatic rule (kalman)
    python -m taichi_sph2 regularizer=adaptive regularizer.rule=paper  # seed eq. (9)
    python -m taichi_sph2 -m regularizer=none,fixed,adaptive_paper,kalman
    python -m taichi_sph2 -m regularizer=fixed regularizer.lam=1e-6,1e-4,1e-2
    python -m taichi_sph2 output.checkpoint_every=0.1                 # checkpoints/step_<n>.npz
    python -m taichi_sph2 restart=runs/taylor_green/DIR scene.t_end=2  # continue that run there

A restart (``restart=PATH``, or ``auto``: the run directory's latest checkpoint if any)
continues in the checkpoint's run directory; the run-dir guard lets exactly that case through
(docs/metrics.md, "Checkpoint and restart").

Exit codes of a single run (its status in result.json)::

    0    ok
    1    failed       (an error during the run, e.g. a full disk; the reason is in result.json)
    2    invalid      (a bad config, a run directory that already holds a run, or a
                      restart from an incompatible checkpoint: one ``error: ...`` line on
                      stderr, nothing written)
    3    diverged
    130  interrupted  (SIGINT / SIGTERM; everything written so far is kept)

A sweep (``-m``) runs every job whatever the others do, prints a summary (the count per status
and each run that is not ok) and exits 0 only if every run is ok, 130 if one was interrupted
(the jobs after it are skipped), else 1. Hydra's own composition errors (an unknown group
option, a wrong type) print Hydra's short message and exit 2 as well. The last log
line of a run gives its status, the simulated time reached, the reason, the final errors and
the wall time. On a terminal a single run shows its progress on stderr.
"""

import logging
import math
import os
import sys
import time
from pathlib import Path

import hydra
from hydra.core.hydra_config import HydraConfig
from hydra.types import RunMode
from omegaconf import DictConfig

from taichi_sph2.callbacks import EXIT_CODES, SWEEP, summary
from taichi_sph2.callbacks import JOBS as _JOBS

_T0 = time.time()  # files of a rejected run newer than this were written by this process
_MODE: dict = {"multirun": False, "started": False}


def _config_dir() -> str:
    here = Path(__file__).resolve().parent
    for cand in (here / "conf", here.parent / "conf"):  # installed package / source checkout
        if (cand / "config.yaml").exists():
            return str(cand)
    raise FileNotFoundError("taichi_sph2 configuration directory (conf/) not found")


from taichi_sph2.config.schema import register  # noqa: E402

register()


@hydra.main(version_base="1.3", config_path=_config_dir(), config_name="config")
def main(cfg: DictConfig) -> float:
    from taichi_sph2.config.build import build_run

    hc = HydraConfig.get()
    out = Path(os.path.abspath(hc.runtime.output_dir))
    multirun = hc.mode == RunMode.MULTIRUN
    _MODE.update(multirun=multirun, started=True)
    own = _hydra_files(out, hc.output_subdir)  # before anything else is written
    if any(j["status"] == "interrupted" for j in _JOBS):
        _discard(out, own)
        _JOBS.append({"status": "skipped", "dir": str(out),
                      "line": f"skipped: {out}: an earlier job was interrupted"})
        return math.nan
    key = f"hydra.sweep.dir/{hc.sweep.subdir}" if multirun else "hydra.run.dir"
    try:
        job = build_run(cfg, out, dir_key=key)
    except ValueError as exc:
        _discard(out, own)  # an invalid config leaves nothing behind that was not there before
        msg = " ".join(str(exc).split())
        label = f"job {hc.job.num} ({' '.join(hc.overrides.task)}): " if multirun else ""
        sys.stderr.write(f"error: {label}{msg}\n")
        _JOBS.append({"status": "invalid", "dir": str(out), "line": f"invalid: {out}: {msg}"})
        return math.nan
    job.progress = not multirun and sys.stderr.isatty()
    val = job.execute()
    _JOBS.append({"status": job.status, "dir": str(out), "line": job.line})
    return val


def _hydra_files(out: Path, subdir) -> list[Path]:
    """The files Hydra wrote for this job: its ``.hydra/*.yaml`` and the job log, if new (the
    log only if still empty: Hydra appends to a log that was already there)."""
    new = []
    if subdir:
        new += [p for p in (out / subdir).glob("*.yaml") if p.stat().st_mtime >= _T0]
    for h in logging.getLogger().handlers:
        p = Path(os.path.abspath(getattr(h, "baseFilename", "") or "/"))
        if p.parent == Path(os.path.abspath(out)) and p.is_file() and p.stat().st_size == 0 and p.stat().st_mtime >= _T0:
            new.append(p)
    return new


def _discard(out: Path, own: list[Path]) -> None:
    """Remove what Hydra wrote for a rejected job, then its directories if they are empty;
    nothing that was there before is touched."""
    root = logging.getLogger()
    for h in list(root.handlers):
        if Path(os.path.abspath(getattr(h, "baseFilename", "") or "/")) in own:
            root.removeHandler(h)
            h.close()
    for p in own:
        p.unlink(missing_ok=True)
    for d in sorted({p.parent for p in own} | {out}, key=lambda d: -len(d.parts)):
        try:
            d.rmdir()  # only if empty: .hydra/ first, then the run directory
        except OSError:
            pass


def _run() -> int:
    _JOBS.clear()
    SWEEP["code"] = None
    try:
        main()
    except SystemExit as exc:  # Hydra exits 1 on a composition error (before any job)
        if exc.code == 1 and not _MODE["started"]:
            return EXIT_CODES["invalid"]
        raise
    except KeyboardInterrupt:
        sys.stderr.write("interrupted\n")
        return EXIT_CODES["interrupted"]
    if not _JOBS:  # --help, --cfg, or jobs run in other processes (summed up by RunDirGuard)
        return SWEEP["code"] or 0
    if _MODE["multirun"]:
        return summary(_JOBS)
    return EXIT_CODES.get(_JOBS[-1]["status"], 1)


def cli() -> None:
    """Console script ``taichi-sph2``: exits with the codes above."""
    sys.exit(_run())


if __name__ == "__main__":
    cli()
