"""One way to run PySPH's ``taylor_green`` example for the benchmarks that compare with it
(benchmarks/pysph_side_by_side.py, benchmarks/pareto_tgv.py): its environment (a private
HOME and matplotlib directory, the thread count), the command and the "Run took" parse."""

import os
import re
import subprocess
from dataclasses import dataclass
from pathlib import Path

import numpy as np


@dataclass
class PySPHRun:
    returncode: int
    output: str  # stdout and stderr
    loop_s: float  # PySPH's own "Run took" (its solver loop) [s]; nan if it did not say
    results: dict | None  # results.npz (t, l1, linf, p_l1, ...) if written
    out: Path


def run_taylor_green(exe, scheme: str, nx: int, tf: float, out: Path, openmp: bool = False,
                     pfreq: int = 1000000, timeout: float = 3600, extra=()) -> PySPHRun:
    """``pysph run taylor_green --scheme S --nx N --re 2000 --tf T`` into ``out`` (PySPH's time;
    the matched case of docs/metrics.md §8), serial or with OpenMP on 2 threads; ``extra``: more
    of its options (``["--shift-freq", "1"]``: isph's particle shifting, which needs mpi4py)."""
    out = Path(out)
    env = {**os.environ, "HOME": str(out.parent), "MPLCONFIGDIR": str(out.parent / "mpl"),
           "MPLBACKEND": "Agg", "OMP_NUM_THREADS": "2" if openmp else "1"}
    args = ["run", "taylor_green", "--scheme", scheme, "--nx", str(nx), "--re", "2000",
            "--tf", str(tf), "-d", str(out), "--pfreq", str(pfreq)] + (["--openmp"] if openmp else []) + list(extra)
    if "--shift-freq" in extra:
        # PySPH's shift tool reduces over MPI.COMM_WORLD, but PySPH turns mpi4py's automatic
        # MPI_Init off when it imports it ("Attempting to use an MPI routine before
        # initializing MPICH"): start its command line from its own Python with MPI
        # initialised first
        python = Path(exe).with_name("python")
        cmd = [str(python), "-c", "from mpi4py import MPI; import sys; "
               "from pysph.tools.cli import main; sys.argv[0] = 'pysph'; sys.exit(main())"] + args
    else:
        cmd = [str(exe)] + args
    p = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=timeout)
    text = p.stdout + p.stderr
    took = re.search(r"Run took:\s*([0-9.]+)", text)
    res = out / "results.npz"
    return PySPHRun(p.returncode, text, float(took.group(1)) if took else float("nan"),
                    dict(np.load(res)) if res.exists() else None, out)
