"""``python -m taichi_sph2 [overrides]`` (or ``taichi-sph2``): the Hydra entry point.

Default: the paper's experiment, the dynamic ISPH Taylor-Green vortex with the unregularized
full inverse (docs/metrics.md), to t = 1 s, with the scheme the scene chooses (support frames,
the GMLS orthogonal projection, the order-8 hyperviscosity; docs/isph.md §1.4). Examples::

    python -m taichi_sph2                                           # the paper's experiment
    python -m taichi_sph2 scheme=paper                              # with the paper's scheme
    python -m taichi_sph2 regularizer=adaptive                      # the automatic rule (kalman)
    python -m taichi_sph2 regularizer=adaptive_paper                # seed eq. (9)
    python -m taichi_sph2 -m regularizer=none,fixed,adaptive_paper,kalman
    python -m taichi_sph2 -m regularizer=fixed regularizer.lam=1e-6,1e-4,1e-2
    python -m taichi_sph2 experiment=paper_tgv                      # the paper's comparison
    python -m taichi_sph2 scheme/projection=approximate scheme.projection.rtol=1e-10
    python -m taichi_sph2 scene=cavity scene.re=100 time=cfl        # lid-driven, vs Ghia
    python -m taichi_sph2 scene=static_disorder scene.eps=0.5 debug=tiny
    python -m taichi_sph2 output.checkpoint_every=0.1                 # checkpoints/step_<n>.npz
    python -m taichi_sph2 restart=runs/taylor_green/DIR scene.t_end=2  # continue that run there
    python -m taichi_sph2 --cfg job                                 # print the composed config

A restart (``restart=PATH``, or ``auto``: the run directory's latest checkpoint if any)
continues in the checkpoint's run directory; the run-dir guard lets exactly that case through
(docs/metrics.md, "Checkpoint and restart").

Exit codes of a single run (its status in result.json)::

    0    ok
    1    failed       (an error during the run, e.g. a full disk; the reason is in result.json)
    2    invalid      (a bad config or command line, a run directory that already holds a
                      run, cannot be written or is being written by another run, a restart
                      from an incompatible checkpoint or from none that is readable: one
                      ``error: ...`` line on stderr, nothing written)
    3    diverged
    130  interrupted  (SIGINT / SIGTERM; everything written so far is kept)

A sweep (``-m``) runs every job whatever the others do, prints a summary (the count per status
and each run that is not ok) and exits 0 only if every run is ok, 130 if one was interrupted
(the jobs after it are skipped), else 1. Hydra's own errors (a key without ``+``, a wrong type,
an unknown group option, a bad flag) are one ``error: ...`` line and exit 2 as well: Hydra's
stderr is held until the first job starts and its message folded into that line (what it
printed before a job that starts is passed on as it was). The last log
line of a run gives its status, the simulated time reached, the reason, the final errors and
the wall time. On a terminal a single run shows its progress on stderr; elsewhere (a sweep, a
log file) each run logs a ``progress:`` line every 10 % of its steps.

A ``restart=PATH`` keeps the overrides of the run it continues (its ``.hydra/overrides.yaml``:
scene, scheme, checkpoint cadence, ...); those given again on its command line win.
"""

import os

# The run's process: Taichi runs its own thread pool, and a threaded BLAS competing with it
# slowed the pressure solve 6x on 2 cores. Set before NumPy is imported (nothing above imports
# it); an API user's process keeps its own setting.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import logging  # noqa: E402
import math  # noqa: E402
import re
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


_NOISE = ("Set the environment variable HYDRA_FULL_ERROR", "full_key:", "object_type=",
          "Traceback (most recent call last)", "The above exception was the direct cause",
          "During handling of the above exception", "usage: ")


def _one_line(text: str) -> str:
    """Hydra's (or argparse's) message on stderr as one ``error: ...`` line: our own
    ``error:`` line as it is; else Hydra's lines without its hints, the config search path,
    the frames of a traceback or ``base_*`` schema options, joined by ``; ``."""
    lines = [ln.rstrip() for ln in text.splitlines()]
    ours = [ln for ln in lines if ln.startswith("error: ")]
    if ours:
        return ours[-1]
    flag = [ln.split(": error: ", 1)[1] for ln in lines if ": error: " in ln]
    if flag:  # argparse: 'usage: ...' lines, then '<prog>: error: ...'
        return f"error: {flag[-1]}"
    traceback = any(ln.startswith("Traceback (most recent call last)") for ln in lines)
    parts: list[str] = []
    options: list[str] | None = None
    search = False
    for ln in lines:
        s = ln.strip()
        if not s or s.startswith(_NOISE) or (traceback and ln[:1].isspace()):
            continue
        if s == "Config search path:":
            search = True
            continue
        if search and s.startswith("provider="):
            continue
        if options is not None and ln.startswith("\t"):
            if not s.startswith("base_"):  # the schema a group's options extend
                options.append(s)
            continue
        if options is not None:
            parts[-1] += " " + ", ".join(options)
            options = None
        if s.startswith("Available options in"):
            options = []
            s = "a" + s[1:]
        parts.append(s.rstrip("."))
    if options is not None and parts:
        parts[-1] += " " + ", ".join(options)
    msg = "; ".join(parts) or "invalid command line"
    better = _unknown_key(msg)
    return "error: " + re.sub(r"\s+", " ", better or msg)


def _unknown_key(msg: str) -> str | None:
    """Hydra's "Could not override 'scene.dxx'; To append to your config use +scene.dxx=...;
    Key 'dxx' not in 'TaylorGreenConf'" as what the user typed, the node's valid options and
    the closest one (its advice to append would add a key no code reads, and the class is
    internal); None where the message is another."""
    m = re.search(r"Could not override '([\w./]+)'", msg)
    if not m or "To append to your config" not in msg:
        return None
    from taichi_sph2.config.options import unknown_key

    cls = re.search(r"Key '\w+' not in '(\w+)'", msg)
    return unknown_key(m.group(1), cls.group(1) if cls else None)


@hydra.main(version_base="1.3", config_path=_config_dir(), config_name="config")
def main(cfg: DictConfig) -> float:
    from taichi_sph2.callbacks import STDERR, abandon
    from taichi_sph2.job import build_run
    from taichi_sph2.io import lock

    sys.stderr.write(STDERR.give_back())  # Hydra's composition went well: its warnings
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
        try:  # a single run holds it already (RunDirGuard, before Hydra's first file)
            lock.acquire(out)
        except lock.InUse as exc:
            raise ValueError(f"{key}={exc}") from None
        cfg, kept = _continued(cfg, hc)
        job = build_run(cfg, out, dir_key=key)
    except (ValueError, OSError) as exc:
        _discard(out, own)  # an invalid config leaves nothing behind that was not there before
        if not multirun:
            abandon()  # nor the parents the run-dir guard made for it (runs/<study>/)
        msg = " ".join(str(exc).split())
        label = f"job {hc.job.num} ({' '.join(hc.overrides.task)}): " if multirun else ""
        sys.stderr.write(f"error: {label}{msg}\n")
        _JOBS.append({"status": "invalid", "dir": str(out), "line": f"invalid: {out}: {msg}"})
        return math.nan
    if kept:   # only now: a refused restart writes nothing, not even this line of the log
        logging.getLogger("taichi_sph2").info("restart: the run's own overrides %s", " ".join(kept))
    # a bar on a terminal (a single run), else progress lines in the log (docs/user_guide.md)
    job.progress = "bar" if not multirun and sys.stderr.isatty() else "log"
    try:
        val = job.execute()
    finally:
        lock.release(out)
    _JOBS.append({"status": job.status, "dir": str(out), "line": job.line})
    return val


def _continued(cfg: DictConfig, hc) -> tuple[DictConfig, list[str]]:
    """A ``restart=PATH`` keeps the overrides of the run it continues (its
    ``.hydra/overrides.yaml``): the same scene, scheme and checkpoint cadence without
    repeating them; an override given again on the restart's command line (``scene.t_end``,
    ``output.*``, ``objective.*``, ...) replaces the run's own. ``auto`` (a requeued job, the
    same command line) and a run without ``.hydra`` are taken as they are. Returns the config
    and the overrides kept (logged by the caller once the run is valid)."""
    restart = cfg.get("restart")
    if restart is None or str(restart) in ("auto", ""):
        return cfg, []
    from hydra import compose
    from hydra.core.override_parser.overrides_parser import OverridesParser
    from omegaconf import OmegaConf

    from taichi_sph2.io import checkpoint

    sub = Path(str(hc.output_subdir)).parts[0] if hc.output_subdir else ".hydra"  # the run's
    f = checkpoint.run_dir_of(restart) / sub / "overrides.yaml"
    if not f.is_file():
        return cfg, []
    try:
        old = [str(o) for o in OmegaConf.load(f)]
        parser = OverridesParser.create()
        new = list(hc.overrides.task)
        given = {o.key_or_group for o in parser.parse_overrides(new)}
        kept = [o for o, p in zip(old, parser.parse_overrides(old)) if p.key_or_group not in given]
        if not kept:
            return cfg, []
        return compose(config_name=hc.job.config_name, overrides=[*kept, *new]), kept
    except Exception as exc:  # Hydra's composition errors: one line, like the command line's
        raise ValueError(f"restart={restart}: the run's overrides ({f}) with this command "
                         f"line do not compose: {type(exc).__name__}: {exc}") from exc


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
    from taichi_sph2.io import lock

    lock.release(out)  # its lock file goes too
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
    from taichi_sph2.callbacks import STDERR, TAKEN, abandon

    _JOBS.clear()
    SWEEP["code"] = None
    _MODE.update(multirun=False, started=False)
    STDERR.hold()
    try:
        main()
    except SystemExit as exc:  # Hydra exits 1 on a composition error (before any job),
        held = STDERR.give_back()  # argparse 2 on a bad flag, RunDirGuard 2 on a bad dir
        if exc.code in (1, 2) and not _MODE["started"]:
            if "dir" in TAKEN:  # Hydra failed after the guard took the run directory
                _discard(TAKEN["dir"], _hydra_files(TAKEN["dir"], TAKEN["subdir"]))
            abandon()  # and a sweep's multirun.yaml, the directories the guard made
            sys.stderr.write(_one_line(held) + "\n")
            return EXIT_CODES["invalid"]
        sys.stderr.write(held)
        raise
    except KeyboardInterrupt:
        sys.stderr.write(STDERR.give_back())
        sys.stderr.write("interrupted\n")
        return EXIT_CODES["interrupted"]
    finally:
        sys.stderr.write(STDERR.give_back())  # --help, --cfg: whatever Hydra printed there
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
