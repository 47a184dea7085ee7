"""cfg -> a runnable job. The only reader of the config: everything below gets plain values.

Validation happens here, before ``ti.init``: unknown regularizer names or options, unknown
kernels and bad runtime settings raise ``ValueError`` naming the key and the allowed values.
"""

import signal
import time
from dataclasses import dataclass
from pathlib import Path

from omegaconf import DictConfig, OmegaConf

SCENES = ("taylor_green_kinematic",)


@dataclass
class Job:
    cfg: DictConfig
    out_dir: Path
    scene_cfg: object
    runtime_cfg: object

    def execute(self) -> float:
        """Run, write metrics.csv and result.json; never raise for a physics failure."""
        from taichi_sph2 import runtime
        from taichi_sph2.io.writer import RunWriter, git_commit
        from taichi_sph2.scenes import taylor_green_kinematic as scene

        stop = {"stop": False}

        def handler(signum, frame):
            stop["stop"] = True

        old = {s: signal.signal(s, handler) for s in (signal.SIGINT, signal.SIGTERM)}
        writer = RunWriter(self.out_dir)
        t0 = time.perf_counter()
        last = {}
        try:
            runtime.init(self.runtime_cfg)
            status, info = scene.run(
                self.scene_cfg, on_row=lambda r: (writer.row(r), last.update(r)),
                should_stop=lambda: stop["stop"],
            )
        except Exception as exc:  # a crash is recorded, not propagated into the sweep
            status, info = "failed", {"reason": f"{type(exc).__name__}: {exc}"}
        finally:
            for s, h in old.items():
                signal.signal(s, h)
            writer.close()
        writer.result({
            "status": status, "info": info, "wall_s": time.perf_counter() - t0,
            "config": OmegaConf.to_container(self.cfg, resolve=True),
            "versions": runtime.versions(), "git_commit": git_commit(),
            "pipeline": ["advect_exact_rk4", "sph2_operators", "metrics"],
            "summary": last,
        })
        print(f"[taichi_sph2] {status}: {self.out_dir} ({writer.rows} metrics rows)")
        return float(last.get("err_grad_vx", float("nan")))


def build_run(cfg: DictConfig, out_dir: Path) -> Job:
    from taichi_sph2.kernels import KERNELS
    from taichi_sph2.regularizers import make_regularizer
    from taichi_sph2.runtime import RuntimeConfig
    from taichi_sph2.scenes.taylor_green_kinematic import KinematicTGVConfig

    sc = OmegaConf.to_container(cfg.scene, resolve=True)
    name = sc.pop("name")
    if name not in SCENES:
        raise ValueError(f"scene.name={name!r} is not one of {SCENES}")
    if cfg.kernel not in KERNELS:
        raise ValueError(f"kernel={cfg.kernel!r} is not one of {sorted(KERNELS)}")
    reg = OmegaConf.to_container(cfg.regularizer, resolve=True)
    reg_name = reg.pop("name")
    make_regularizer(reg_name, 2, **reg)  # validates name and options before any work
    rt = RuntimeConfig(**OmegaConf.to_container(cfg.runtime, resolve=True))
    rt.validate()
    try:
        scene_cfg = KinematicTGVConfig(
            **{**sc, "output_times": tuple(sc.get("output_times", ()))},
            kernel=cfg.kernel, regularizer=reg_name, regularizer_options=reg,
        )
    except TypeError as exc:
        raise ValueError(f"scene: {exc}") from exc
    return Job(cfg, out_dir, scene_cfg, rt)
