"""cfg -> a runnable job. The only reader of the config: everything below gets plain values.

Every check happens here, before ``ti.init`` and before anything is written: unknown scene,
kernel, regularizer or effect names, unknown or out-of-range options, bad runtime settings all
raise ``ValueError`` naming the key and the allowed values.
"""

import logging
import signal
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from omegaconf import DictConfig, OmegaConf


@dataclass
class Job:
    cfg: DictConfig
    out_dir: Path
    spec: object
    runtime_cfg: object

    def execute(self) -> float:
        """Run, write metrics.csv, snapshots and result.json; never raise for a failed run."""
        from taichi_sph2 import runtime
        from taichi_sph2.io.writer import RunWriter, git_commit
        from taichi_sph2.scenes.runner import run

        stop = {"stop": False}

        def handler(signum, frame):
            stop["stop"] = True

        old = {s: signal.signal(s, handler) for s in (signal.SIGINT, signal.SIGTERM)}
        writer = RunWriter(self.out_dir)
        t0 = time.perf_counter()
        last: dict = {}
        started: dict = {}
        try:
            runtime.init(self.runtime_cfg)
            status, info = run(
                self.spec, on_row=lambda r: (writer.row(r), last.update(r)),
                on_snapshot=writer.snapshot, should_stop=lambda: stop["stop"],
                on_start=lambda i: (started.update(i), writer.log_start(i)),
            )
        except Exception as exc:  # recorded, not propagated: a sweep goes on
            status, info = "failed", {**started, "reason": f"{type(exc).__name__}: {exc}"}
        finally:
            for s, h in old.items():
                signal.signal(s, h)
            writer.close()
        writer.result({
            "status": status, "info": info, "wall_s": time.perf_counter() - t0,
            "config": OmegaConf.to_container(self.cfg, resolve=True),
            "versions": runtime.versions(), "git_commit": git_commit(),
            "summary": last,
        })
        logging.getLogger("taichi_sph2").info("%s: %s (%d metrics rows)", status, self.out_dir,
                                              writer.rows)
        val = last.get("err_grad_vx", float("nan"))
        return float(val) if status == "ok" else float("nan")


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
    make_regularizer(reg_name, 2, **reg)  # validates the options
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
    return spec, rt


def build_run(cfg: DictConfig, out_dir: Path) -> Job:
    spec, rt = build_spec(cfg)
    return Job(cfg, out_dir, spec, rt)
