"""Compile time: a cold offline cache, a warm one, and the second job of a lambda sweep.

    python benchmarks/compile_time.py

Each measurement is a fresh process running `static_disorder` (n = 40) through the CLI with
its own TI_OFFLINE_CACHE_FILE_PATH; reported is the first step's wall time (kernel
compilation plus one evaluation) read from metrics.csv, and the cache files it added.
"""

import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pandas as pd


def run(cache, run_dir, extra=()):
    env = {**os.environ, "TI_SKIP_VERSION_CHECK": "ON", "TI_OFFLINE_CACHE_FILE_PATH": str(cache)}
    t = time.perf_counter()
    subprocess.run([sys.executable, "-m", "taichi_sph2", "scene=static_disorder", "scene.n=40",
                    "regularizer=fixed", *extra, f"hydra.run.dir={run_dir}"], env=env, check=True,
                   capture_output=True)
    wall = time.perf_counter() - t
    first = float(pd.read_csv(Path(run_dir) / "metrics.csv")["wall_first_step_s"].iloc[0])
    files = sum(1 for p in Path(cache).rglob("*.tic"))
    return wall, first, files


def main():
    with tempfile.TemporaryDirectory() as tmp:
        cache = Path(tmp) / "ticache"
        rows = [("cold cache", *run(cache, f"{tmp}/a", ["regularizer.lam=1e-4"])),
                ("warm cache, same config", *run(cache, f"{tmp}/b", ["regularizer.lam=1e-4"])),
                ("warm cache, next lambda of a sweep", *run(cache, f"{tmp}/c", ["regularizer.lam=1e-2"]))]
    print("| case | process wall (s) | first step incl. compile (s) | cache files |")
    print("|---|---|---|---|")
    for name, wall, first, files in rows:
        print(f"| {name} | {wall:.2f} | {first:.3f} | {files} |")


if __name__ == "__main__":
    main()
