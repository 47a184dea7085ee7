"""Build docs/automatic_regularizer.md from the oracle-study reports (issue #9).

    python -m taichi_sph2 experiment=oracle_kinematic hydra.sweep.dir=runs/oracle_kin
    python -m taichi_sph2 experiment=oracle_static hydra.sweep.dir=runs/oracle_static
    python -m analysis report runs/oracle_kin -o runs/oracle_kin/report
    python -m analysis report runs/oracle_static -o runs/oracle_static/report
    python -m taichi_sph2 -m scene=taylor_green_shifted regularizer=none,adaptive,fixed_lam1e-4,kalman,conditioning study=tgv_shifted hydra.sweep.dir=runs/shift
    python -m taichi_sph2 -m scene=taylor_green_shifted regularizer=fixed_lam1e-6,fixed_lam1e-5,fixed_lam1e-3,fixed_lam1e-2,fixed_lam1e-1 study=tgv_shifted hydra.sweep.dir=runs/shift_fixed
    python -m analysis report runs/shift runs/shift_fixed -o runs/shift_all_report
    python scripts/oracle_page.py runs/oracle_kin/report runs/oracle_static/report runs/shift_all_report > docs/automatic_regularizer.md
"""

import sys
from pathlib import Path

import pandas as pd

CANDIDATES = ["none", "adaptive", "adaptive_operator_prior", "conditioning", "conditioning_tau0.25",
              "hybrid", "evidence", "gcv", "tsvd", "kalman"]


def short(case: str) -> str:
    return (case.replace("experiment=oracle_kinematic ", "").replace("experiment=oracle_static ", "")
            .replace("kernel.h_over_dx=", "h/dx=").replace("scene.k=3.141592653589793", "k=π")
            .replace("scene.k=6.283185307179586", "k=2π").replace("scene.k=12.566370614359172", "k=4π")
            .replace("scene.", ""))


def worst(rep: Path, err: str):
    w = pd.read_csv(rep / f"oracle_worst_{err}.csv", index_col=0)
    w = w[w["label"].isin(CANDIDATES)].copy()
    w["where"] = w["case"].map(short) + ", t = " + w["t"].map(lambda t: f"{t:g}")
    return w[["label", "median_ratio", "worst_ratio", "where"]].to_markdown(index=False, floatfmt=".2f")


def per_time(rep: Path, err: str, label: str):
    t = pd.read_csv(rep / f"oracle_{err}.csv", index_col=0)
    t = t[t["label"] == label].copy()
    t["case"] = t["case"].map(short)
    return t.pivot_table(index="t", columns="case", values="ratio").to_markdown(floatfmt=".2f")


def main(kin, static, dyn):
    kin, static, dyn = Path(kin), Path(static), Path(dyn)
    verdict = (Path(__file__).parent / "oracle_verdict.md").read_text().strip()
    print(f"""# An automatic regularizer: the oracle study (issue #9)

Produced by the commands in `scripts/oracle_page.py` with the code of this commit. The
*oracle* is, per case and output time, the best fixed λ of the log grid 1e-6 … 1e-1 chosen
afterwards; every entry is a regularizer's relative L2 error divided by the oracle's
(< 1 beats it). Goal: ERR ∇²v_x within 1.2× and ERR ∇v_x within 1.1× at every time, every case.

## Candidates

* `adaptive`: the paper's λ_i = ‖H_i − H0‖²_F / n with the zero prior;
* `adaptive_operator_prior`: the same λ, prior x̄ = H0⁻¹y;
* `conditioning` (new): λ_i = s σ0² max(0, 1 − σ_min(M_i)² / (τσ0)²), σ0 = σ_min(H0),
  τ = 0.1, s = τ²/4, operator prior (`taichi_sph2/regularizers/conditioning.py` gives the
  reasoning: bound the noise amplification of the Tikhonov filter where, and only where, the
  stencil is worse conditioned than the lattice);
* `conditioning_tau0.25`: the same rule with τ = 0.25;
* `evidence`, `gcv`: λ per particle and field from the over-determined per-neighbour system;
* `hybrid` (new): the conditioning ridge where σ_min(M_i) < τσ0, GCV elsewhere
  (`taichi_sph2/regularizers/hybrid.py`);
* `kalman`: the appendix's local-level filter, decoupled variant, Q = q Δt Γ⁻¹ with q = 1 and
  R = prior_var ‖ΔH‖²/n with prior_var = 0.01 (the default since this study; only the ratio
  q Δt / prior_var matters). It carries the Hessian along each particle's history, which
  no per-step rule can;
* `tsvd` as a further baseline.

## Kinematic Taylor–Green family (h/dx ∈ {{1.2, 1.5}}, k ∈ {{π, 2π}}, to t = 2 s)

ERR ∇²v_x / oracle:

{worst(kin, "err_lap_vx")}

ERR ∇v_x / oracle:

{worst(kin, "err_grad_vx")}

`kalman` per case and time (ERR ∇²v_x / oracle):

{per_time(kin, "err_lap_vx", "kalman")}

`kalman` per case and time (ERR ∇v_x / oracle):

{per_time(kin, "err_grad_vx", "kalman")}

`conditioning` per case and time (ERR ∇²v_x / oracle):

{per_time(kin, "err_lap_vx", "conditioning")}

`hybrid` per case and time (ERR ∇²v_x / oracle):

{per_time(kin, "err_lap_vx", "hybrid")}

![oracle ratio](figures/fig7_oracle_err_lap_vx.png)

## Static disordered layouts (ε ∈ {{0.1, 0.3, 0.5}}, k ∈ {{2π, 4π}}, two seeds)

ERR ∇²v_x / oracle:

{worst(static, "err_lap_vx")}

ERR ∇v_x / oracle:

{worst(static, "err_grad_vx")}

## Inside the dynamic TGV (with PS-A shifting; without it every variant breaks down)

ERR ∇²v_x / oracle (the oracle from the fixed-λ grid run on the same shifted scene):

{worst(dyn, "err_lap_vx")}

ERR ∇v_x / oracle:

{worst(dyn, "err_grad_vx")}

## Verdict

{verdict}
""")


if __name__ == "__main__":
    main(*sys.argv[1:4])
