"""Build docs/results.md from analysis reports of the named experiments.

    python -m taichi_sph2 experiment=paper_tgv_kinematic hydra.sweep.dir=runs/kin
    python -m taichi_sph2 experiment=paper_tgv hydra.sweep.dir=runs/dyn
    python -m taichi_sph2 -m scene=taylor_green_shifted regularizer=none,adaptive_paper,fixed_lam1e-4,kalman,kalman_ungated,conditioning study=tgv_shifted hydra.sweep.dir=runs/shift
    for d in kin dyn shift; do python -m analysis report runs/$d -o runs/$d/report; done
    python scripts/results_page.py runs/kin/report runs/dyn/report runs/shift/report > docs/results.md
"""

import sys
from pathlib import Path

import pandas as pd


def fmt(v):
    return "–" if pd.isna(v) else f"{v:.2e}"


def kinematic(rep: Path):
    k = pd.read_csv(rep / "kinematic_table.csv", index_col=0)
    out = ["| regularizer | " + " | ".join(
        f"t={t}: ∇u (1) / ∇u (2) / ∇²u / max κ" for t in ("0.2", "0.29", "0.4", "0.5")) + " |",
        "|---|" + "---|" * 4]
    for label, r in k.iterrows():
        cells = []
        for t in ("0.2", "0.29", "0.4", "0.5"):
            cells.append(" / ".join(fmt(r.get(f"{n}@t={t}")) for n in
                                    ("err_grad1_vx", "err_grad_vx", "err_lap_vx", "cond_max")))
        out.append(f"| {label} | " + " | ".join(cells) + " |")
    return "\n".join(out)


def per_time_table(rep: Path, times, cols, status_with_time=True):
    """One row per regularizer: its status and ``cols`` joined by " / " at each time."""
    s = pd.read_csv(rep / "err_summary.csv")
    out = ["| regularizer | status | " + " | ".join(f"t={t:g}" for t in times) + " |",
           "|---|---|" + "---|" * len(times)]
    for label, g in s.groupby("label"):
        st, tf = g["status"].iloc[0], g["t_fail"].iloc[0]
        status = f"{st} at t = {tf:g} s" if st != "ok" and status_with_time else st
        cells = []
        for t in times:
            r = g[(g["t"] - t).abs() < 1e-9]
            cells.append("–" if r.empty else " / ".join(fmt(r[c].iloc[0]) for c in cols))
        out.append(f"| {label} | {status} | " + " | ".join(cells) + " |")
    return "\n".join(out)


def late(rep: Path, times=(1.0, 1.5, 2.0)):
    return per_time_table(rep, times, ("err_grad_vx", "err_lap_vx", "cond_max"))


def dynamic(rep: Path, times):
    return per_time_table(rep, times, ("err_grad_vx", "err_lap_vx", "err_u"))


def main(kin, dyn, shift):
    kin, dyn, shift = map(Path, (kin, dyn, shift))
    print(f"""# Results: the paper's Taylor-Green experiments, produced by the package

Produced by the commands in `scripts/results_page.py` (its docstring); the runs were made with
commit 026e3cb (the shifted `kalman`/`kalman_ungated` runs: e463be6, after the shifting fix),
whose numerics later commits do not change; relative L2 errors over all particles (docs/metrics.md §4); Δx = 0.05, h = 1.2Δx,
Δt = 1e-3 s, k = π.

## Kinematic surrogate (docs/metrics.md §3.2, `experiment=paper_tgv_kinematic`)

Particles advected by the exact velocity, operators applied to the exact field. Per cell:
∇u from SPH(1) / ∇u from SPH(2) / ∇²u / max κ(M).

{kinematic(kin)}

Later times (ERR ∇u (2) / ∇²u / max κ), the hard case "particles squeezed by the TGV strain"
of the stability suite:

{late(kin)}

The full inverse breaks down between t = 0.2 and 0.29 s (max κ(M) 17 → 2.3e3 → 1.1e5), as the
seed paper shows. Every memoryless regularizer removes most of the burst in ⟨∇u⟩(2) while
the Laplacian error still grows (docs/operators.md §6.5: ⟨∇⟩(2) is damped against Hessian errors by
G_i, the Laplacian is not). The Kalman history (`kalman`, the default rule of `adaptive`
since the oracle study of docs/automatic_regularizer.md: decoupled, `prior_var = 0.01`,
conditioning gate `tau = 0.3`) is the exception: it carries each particle's last
well-conditioned Hessian through the breakdown: its Laplacian error is 2–6x below the best
fixed λ at t = 0.29–0.5. Before the breakdown the zero-prior regularizers (the paper's
`adaptive_paper`, large fixed λ) are worse than the full inverse: they shrink the Hessian
towards zero.

![errors](figures/fig3_errors_taylor_green_kinematic.png)

![lambda](figures/fig1_lambda_taylor_green_kinematic.png)

The paper's adaptive λ concentrates where the layout is stretched, but also at the vortex centres,
where the layout is only rotated: ‖ΔH‖ is not rotation invariant (docs/regularizers.md §4.5).

![cost](figures/fig5_accuracy_cost_taylor_green_kinematic.png)

## Dynamic ISPH, no shifting (the paper's set-up, `experiment=paper_tgv`)

Per cell: ERR ∇u / ERR ∇²u / ERR u.

{dynamic(dyn, (0.1, 0.2, 0.29))}

Without particle shifting every variant breaks down between t ≈ 0.27 and 0.30 s: the layout
degenerates along the stretching lines of the hyperbolic points, and the instability then
grows within a few steps (the run stops when an error passes `output.diverge_threshold`).
This holds even with the classical Laplacian in the PPE and SPH(1) gradients and
divergence, so it is the projection scheme on the degenerate layout rather than the SPH(2)
inverse alone; regularization delays it by ~0.03 s at most.

## Dynamic ISPH with PS-A shifting (`scene=taylor_green_shifted`, not in the paper)

Per cell: ERR ∇u / ERR ∇²u / ERR u.

{dynamic(shift, (0.29, 0.5, 1.0))}

![shifted](figures/fig3_errors_taylor_green_shifted.png)
""")


if __name__ == "__main__":
    main(*sys.argv[1:4])
