"""``python -m taichi_sph2 [overrides]``: the Hydra entry point.

Default: the paper's experiment, the dynamic ISPH Taylor-Green vortex with the unregularized
full inverse (formulation.md §9.1). Examples::

    python -m taichi_sph2 regularizer=adaptive                      # the automatic rule (kalman)
    python -m taichi_sph2 regularizer=adaptive regularizer.rule=paper  # seed eq. (9)
    python -m taichi_sph2 -m regularizer=none,fixed,adaptive_paper,kalman
    python -m taichi_sph2 -m regularizer=fixed regularizer.lam=1e-6,1e-4,1e-2
"""

from pathlib import Path

import hydra
from hydra.core.hydra_config import HydraConfig
from omegaconf import DictConfig


def _config_dir() -> str:
    here = Path(__file__).resolve().parent
    for cand in (here / "conf", here.parent / "conf"):  # installed package / source checkout
        if (cand / "config.yaml").exists():
            return str(cand)
    raise FileNotFoundError("taichi_sph2 configuration directory (conf/) not found")


from taichi_sph2.config.schema import register

register()


@hydra.main(version_base="1.3", config_path=_config_dir(), config_name="config")
def main(cfg: DictConfig) -> float:
    from taichi_sph2.config.build import build_run

    out = Path(HydraConfig.get().runtime.output_dir)
    try:
        job = build_run(cfg, out)
    except ValueError:
        _discard(out)  # an invalid config leaves no run directory behind
        raise
    return job.execute()


def _discard(out: Path) -> None:
    """Remove a run directory that holds only Hydra's own files (.hydra/, the job log)."""
    import shutil

    if out.is_dir() and all(p.name in (".hydra", "__main__.log", "main.log") or
                            p.suffix == ".log" for p in out.iterdir()):
        shutil.rmtree(out, ignore_errors=True)


def cli() -> None:
    """Console script ``taichi-sph2``."""
    main()


if __name__ == "__main__":
    main()
