"""Cost of finished runs by effect, from analysis reports (BENCHMARKS.md §8).

    python -m analysis report runs/abc_kin -o runs/abc_kin/report
    python benchmarks/run_cost.py runs/abc_kin/report [more reports]

Run from the repository root (it reads each run's metrics.csv through the ``run_dir`` of the
report's err_summary.csv). Per run: wall seconds of the job, µs per particle-step of the loop
without its first (compiling) step (cost.csv's ``us_per_particle_step``), and each effect's
µs per particle-step (its wall over every step taken, the first included) with its share of
the loop.
"""

import sys
from pathlib import Path

import pandas as pd

NOT_EFFECTS = {"wall_s", "wall_loop_s", "wall_first_step_s", "wall_per_step_s", "wall_per_sim_s"}


def table(rep: Path) -> str:
    cost = pd.read_csv(rep / "cost.csv")
    runs = pd.read_csv(rep / "err_summary.csv").groupby("series")["run_dir"].first()
    effects = [c for c in cost.columns
               if c.startswith("wall_") and c.endswith("_s") and c not in NOT_EFFECTS]
    out = [f"| scene | regularizer | status | steps | wall s | first step s | µs/particle-step | "
           + " | ".join(c[5:-2] for c in effects) + " |",
           "|---|---|---|---|---|---|---|" + "---|" * len(effects)]
    for _, r in cost.iterrows():
        steps = int(pd.read_csv(Path(runs[r["series"]]) / "metrics.csv")["step"].iloc[-1])
        per = 1e6 / (r["n_particles"] * steps)
        cells = [f"{r[c] * per:.2f} ({100 * r[c] / r['wall_loop_s']:.0f} %)" for c in effects]
        out.append(f"| {r['scene']} | {r['series']} | {r['status']} | {steps} | {r['wall_s']:.1f} | "
                   f"{r['wall_first_step_s']:.2f} | {r['us_per_particle_step']:.2f} | "
                   + " | ".join(cells) + " |")
    return "\n".join(out)


if __name__ == "__main__":
    print("\n\n".join(table(Path(a)) for a in sys.argv[1:]))
