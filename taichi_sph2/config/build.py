"""cfg -> a runnable job. The only reader of the config: everything below gets plain values.

Every check happens here, before ``ti.init`` and before anything is written: unknown scene,
kernel, regularizer or effect names, unknown keys (``+scene.tend=1``), unknown or out-of-range
options, scene parameters (the scene's particles are built, NumPy only), an ``h/dx`` with too
few lattice neighbours or too much memory (docs/operators.md §3.5), bad runtime settings all raise
``ValueError`` naming the key and the allowed values.
"""

import logging
import signal
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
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


def _positive(name, value, strict=True):
    ok = np.isfinite(value) and (value > 0 if strict else value >= 0)
    if not ok:
        raise ValueError(f"{name}={value} must be {'> 0' if strict else '>= 0'}")


def build_spec(cfg: DictConfig):
    """Validate the whole config and return ``(RunSpec, RuntimeConfig)``."""
    from taichi_sph2.effects import EFFECTS, _load
    from taichi_sph2.kernels import KERNELS
    from taichi_sph2.regularizers import REGULARIZERS, make_regularizer
    from taichi_sph2.runtime import RuntimeConfig
    from taichi_sph2.scenes.runner import SCENES, RunSpec
    from taichi_sph2.time.stepping import TimeStepping

    _check_keys(cfg)
    sc = OmegaConf.to_container(cfg.scene, resolve=True)
    if sc["name"] not in SCENES:
        raise ValueError(f"scene.name={sc['name']!r} is not one of {SCENES}")
    effects = sc.pop("effects") or {}
    _load()
    for name in effects:
        if name not in EFFECTS:
            raise ValueError(f"scene.effects: {name!r} is not one of {sorted(EFFECTS)}")
    for key in ("dx", "U", "rho", "k"):
        _positive(f"scene.{key}", sc[key])
    _positive("scene.nu", sc["nu"], strict=False)
    _positive("scene.t_end", sc["t_end"], strict=False)
    ker = OmegaConf.to_container(cfg.kernel, resolve=True)
    if ker["name"] not in KERNELS:
        raise ValueError(f"kernel.name={ker['name']!r} is not one of {sorted(KERNELS)}")
    _positive("kernel.h_over_dx", ker["h_over_dx"])
    reg = {k: v for k, v in OmegaConf.to_container(cfg.regularizer, resolve=True).items()
           if v is not None}
    reg_name = reg.pop("name")
    if reg_name not in REGULARIZERS:
        raise ValueError(f"regularizer.name={reg_name!r} is not one of {sorted(REGULARIZERS)}")
    reg_obj = make_regularizer(reg_name, 2, **reg)  # validates the options
    ts = TimeStepping(**OmegaConf.to_container(cfg.time, resolve=True))
    ts.validate()
    out = OmegaConf.to_container(cfg.output, resolve=True)
    _positive("output.metrics_every", out["metrics_every"])
    nb = OmegaConf.to_container(cfg.neighbors, resolve=True)
    if nb["on_overflow"] not in ("grow", "error"):
        raise ValueError(f"neighbors.on_overflow={nb['on_overflow']!r} is not one of ('grow', 'error')")
    if nb["capacity"] is not None and nb["capacity"] < 1:
        raise ValueError(f"neighbors.capacity={nb['capacity']} must be >= 1 or null")
    _positive("neighbors.lam_A", nb["lam_A"], strict=False)
    rt = RuntimeConfig(**OmegaConf.to_container(cfg.runtime, resolve=True))
    rt.validate()
    spec = RunSpec(
        scene=sc["name"], scene_params=sc, effects=effects, kernel=ker["name"],
        h_over_dx=float(ker["h_over_dx"]), regularizer=reg_name, regularizer_options=reg,
        capacity=nb["capacity"], on_overflow=nb["on_overflow"], lam_A=float(nb["lam_A"]),
        time=ts, metrics_every=float(out["metrics_every"]),
        output_times=tuple(out["output_times"]), diverge_threshold=float(out["diverge_threshold"]),
        snapshots=bool(out["snapshots"]),
    )
    # effect parameters are validated by constructing them (cheap, no Taichi)
    from taichi_sph2.effects import make_effect

    for name, params in effects.items():
        try:
            make_effect(name, **(params or {}))
        except TypeError as exc:
            raise ValueError(f"scene.effects.{name}: {exc}") from exc
    _check_scene(spec, KERNELS[ker["name"]].support_factor, reg_obj)
    return spec, rt


def _check_keys(cfg: DictConfig) -> None:
    """Reject keys that no code reads (``+scene.tend=1`` would be stored and ignored)."""
    import difflib
    from dataclasses import fields

    from taichi_sph2.config.schema import GROUPS

    allowed = {"study", *GROUPS}
    for key in cfg:
        if key not in allowed:
            raise ValueError(f"{key} is not a config key (allowed: {', '.join(sorted(allowed))})")
    for group, node in GROUPS.items():
        names = [f.name for f in fields(node)]
        for key in cfg[group]:
            if key not in names:
                close = difflib.get_close_matches(str(key), names, n=1)
                hint = f"; did you mean {group}.{close[0]}?" if close else ""
                raise ValueError(f"{group}.{key} is not a {group} option (allowed: "
                                 f"{', '.join(names)}){hint}")


#: a run asks for twice the SPH(2) unknowns among the lattice neighbours (10 in 2D)
RUN_NEIGHBOUR_FACTOR = 2


def _check_scene(spec, support_factor: float, reg) -> None:
    """Scene parameters (by building the scene's particles: NumPy, no Taichi), the time step,
    and an h/dx with enough neighbours and memory (docs/operators.md §3.5)."""
    from taichi_sph2.operators.limits import check_support, sph2_unknowns
    from taichi_sph2.scenes.runner import _setup

    sc = _setup(spec)
    spec.time.resolve(sc.t_end, sc.exact, spec.h_over_dx * sc.dx)
    check_support(2, support_factor, spec.h_over_dx, len(sc.x), name="kernel.h_over_dx",
                  need=RUN_NEIGHBOUR_FACTOR * sph2_unknowns(2), capacity=spec.capacity,
                  lattice_h0=getattr(reg, "h0", "lattice") != "continuum")


def build_run(cfg: DictConfig, out_dir: Path, dir_key: str = "out_dir") -> Job:
    """Validate ``cfg`` and refuse a directory that already holds a run (never overwrite)."""
    spec, rt = build_spec(cfg)
    for name in ("result.json", "metrics.csv", "pipeline.json"):
        if (Path(out_dir) / name).exists():
            raise ValueError(f"{dir_key}={out_dir} already holds a run ({name}): "
                             "choose a new directory")
    return Job(cfg, out_dir, spec, rt)
