"""Build docs/automatic_regularizer.md from the oracle-study reports (issue #9).

    R=runs/oracle
    python -m taichi_sph2 experiment=oracle_kinematic hydra.sweep.dir=$R/okin
    python -m taichi_sph2 experiment=oracle_holdout hydra.sweep.dir=$R/ohold
    python -m taichi_sph2 experiment=oracle_static hydra.sweep.dir=$R/ostatic
    python -m taichi_sph2 experiment=paper_tgv hydra.sweep.dir=$R/dyn
    python -m taichi_sph2 experiment=paper_tgv regularizer=kalman_ungated,conditioning hydra.sweep.dir=$R/dyn_extra
    python -m taichi_sph2 -m scene=taylor_green_shifted regularizer=none,adaptive_paper,fixed_lam1e-4,kalman,kalman_ungated,conditioning study=tgv_shifted hydra.sweep.dir=$R/shift
    python -m taichi_sph2 -m scene=taylor_green_shifted regularizer=fixed_lam1e-6,fixed_lam1e-5,fixed_lam1e-3,fixed_lam1e-2,fixed_lam1e-1 study=tgv_shifted hydra.sweep.dir=$R/shift_fixed
    for d in okin ohold ostatic; do python -m analysis report $R/$d -o $R/$d/report; done
    python -m analysis report $R/dyn $R/dyn_extra -o $R/dyn/report
    python -m analysis report $R/shift $R/shift_fixed -o $R/shift_all_report
    python scripts/oracle_page.py $R/okin/report $R/ohold/report $R/ostatic/report $R/dyn/report $R/shift_all_report > docs/automatic_regularizer.md
"""

import sys
from pathlib import Path

import pandas as pd

CANDIDATES = ["none", "adaptive_paper", "adaptive_operator_prior", "conditioning", "evidence_pooled",
              "conditioning_tau0.25", "hybrid", "evidence", "gcv", "tsvd", "kalman",
              "kalman_ungated"]
#: the full inverse counts as stable where it is within this factor of the oracle
FI_STABLE = 1.1


def short(case: str) -> str:
    for exp in ("oracle_kinematic", "oracle_static", "oracle_holdout"):
        case = case.replace(f"experiment={exp} ", "")
    return (case.replace("experiment=paper_tgv", "paper set-up (no shifting)")
            .replace("scene=taylor_green_shifted study=tgv_shifted", "PS-A shifting")
            .replace("kernel.h_over_dx=", "h/dx=").replace("scene.k=3.141592653589793", "k=π")
            .replace("scene.k=6.283185307179586", "k=2π").replace("scene.k=12.566370614359172", "k=4π")
            .replace("scene.k=9.42477796076938", "k=3π").replace("scene.", ""))


def _table(rep: Path, err: str) -> pd.DataFrame:
    return pd.read_csv(rep / f"oracle_{err}.csv", index_col=0)


def worst(rep: Path, err: str):
    w = pd.read_csv(rep / f"oracle_worst_{err}.csv", index_col=0)
    w = w[w["label"].isin(CANDIDATES)].copy()
    w["where"] = w["case"].map(short) + ", t = " + w["t"].map(lambda t: f"{t:g}")
    for c in ("median_ratio", "worst_ratio"):  # 2 decimals; an exploded run in powers of ten
        w[c] = w[c].map(lambda v: f"{v:.2f}" if v < 1e3 else f"{v:.1e}")
    return w[["label", "median_ratio", "worst_ratio", "where"]].to_markdown(index=False,
                                                                          disable_numparse=True)


def per_time(rep: Path, err: str, label: str):
    t = _table(rep, err)
    t = t[t["label"] == label].copy()
    t["case"] = t["case"].map(short)
    return t.pivot_table(index="t", columns="case", values="ratio").to_markdown(floatfmt=".2f")


def against_fi(reps: dict[str, Path], labels=("kalman", "kalman_ungated", "conditioning")):
    """Worst err(label) / err(none) over the (case, t) where the full inverse is stable
    (within FI_STABLE of the oracle), per validation family and error."""
    rows = []
    for fam, rep in reps.items():
        for err in ("err_lap_vx", "err_grad_vx"):
            t = _table(rep, err)
            fi = t[t["label"] == "none"].set_index(["case", "t"])
            stable = fi[fi["ratio"] <= FI_STABLE]
            for lab in labels:
                c = t[t["label"] == lab].set_index(["case", "t"])
                both = c.merge(stable[["error"]], left_index=True, right_index=True,
                               suffixes=("", "_fi"))
                if both.empty:
                    continue
                q = both["error"] / both["error_fi"]
                (case, tt) = q.idxmax()
                rows.append({"family": fam, "error": err, "label": lab, "n_points": len(q),
                             "worst_vs_FI": q.max(), "where": f"{short(case)}, t = {tt:g}"})
    return pd.DataFrame(rows).to_markdown(index=False, floatfmt=".3f")


def main(kin, hold, static, dyn, shift):
    kin, hold, static, dyn, shift = map(Path, (kin, hold, static, dyn, shift))
    verdict = (Path(__file__).parent / "oracle_verdict.md").read_text().strip()
    print(f"""# An automatic regularizer: the oracle study (issue #9)

Produced by the commands in `scripts/oracle_page.py`; the runs were made with commits 026e3cb
(`evidence_pooled`: 68cc0ec; the shifted `kalman`/`kalman_ungated` runs: e463be6, after the
shifting fix) of this repository, whose numerics later commits do not change. The
*oracle* is, per case and output time, the best fixed λ of the log grid 1e-6 … 1e-1 chosen
afterwards; every entry is a regularizer's relative L2 error divided by the oracle's
(< 1 beats it). Goal: ERR ∇²v_x within 1.2× and ERR ∇v_x within 1.1× at every time, every case,
and never worse than the full inverse where that is stable.

## Candidates

* `kalman` — **the default rule of `regularizer=adaptive`** since this study: the appendix's
  local-level filter, decoupled variant, Q = q Δt Γ⁻¹ (q = 1), R = prior_var ‖ΔH‖²/n
  (prior_var = 0.01), times the conditioning gate max(0, 1 − σ_min(M_i)²/(τσ0)²) with τ = 0.3
  (σ0 = σ_min(H0)): where the stencil is well conditioned the update is the full inverse, where
  it degenerates the filter carries the particle's last well-posed Hessian
  (`taichi_sph2/regularizers/kalman.py`);
* `kalman_ungated`: the same filter without the gate (τ = ∞; the default before the gate);
* `adaptive_paper` (`adaptive` with `rule=paper`): the paper's λ_i = ‖H_i − H0‖²_F / n, zero prior;
* `adaptive_operator_prior`: the same λ, prior x̄ = H0⁻¹y;
* `conditioning`: λ_i = s σ0² max(0, 1 − σ_min(M_i)² / (τσ0)²), τ = 0.1, s = τ²/4, operator
  prior (`taichi_sph2/regularizers/conditioning.py`: bound the noise amplification of the
  Tikhonov filter where, and only where, the stencil is worse conditioned than the lattice);
  `conditioning_tau0.25` the same with τ = 0.25;
* `evidence`, `gcv`: λ per particle and field from the over-determined per-neighbour system;
* `evidence_pooled`: evidence maximisation with (α, β) shared by all particles, one λ per field
  and evaluation (`taichi_sph2/regularizers/evidence_pooled.py`);
* `hybrid`: the conditioning ridge where σ_min(M_i) < τσ0, GCV elsewhere;
* `tsvd` as a further baseline.

## Kinematic Taylor–Green family (h/dx ∈ {{1.2, 1.5}}, k ∈ {{π, 2π}}, to t = 2 s)

The gate's τ was chosen on this family and the shifted dynamic TGV (τ = 0.1, 0.2, 0.3, 0.4, 0.6
tried; 0.1–0.2 lose up to 2.4× here, 0.4–0.6 lagged the full inverse by up to 1.11× in the
shifted run *as it was then computed*, with a since-fixed defect: the shifting step advanced
the Kalman covariance a second time per step; see the verdict). ERR ∇²v_x / oracle:

{worst(kin, "err_lap_vx")}

ERR ∇v_x / oracle:

{worst(kin, "err_grad_vx")}

`kalman` per case and time (ERR ∇²v_x / oracle):

{per_time(kin, "err_lap_vx", "kalman")}

`kalman` per case and time (ERR ∇v_x / oracle):

{per_time(kin, "err_grad_vx", "kalman")}

`conditioning` per case and time (ERR ∇²v_x / oracle):

{per_time(kin, "err_lap_vx", "conditioning")}

![oracle ratio](figures/fig7_oracle_err_lap_vx.png)

## Held-out kinematic cases (h/dx ∈ {{1.3, 1.35}}, k ∈ {{π, 3π}}; not used for any choice)

ERR ∇²v_x / oracle:

{worst(hold, "err_lap_vx")}

ERR ∇v_x / oracle:

{worst(hold, "err_grad_vx")}

`kalman` per case and time (ERR ∇²v_x / oracle):

{per_time(hold, "err_lap_vx", "kalman")}

## Static disordered layouts (ε ∈ {{0.1, 0.3, 0.5}}, k ∈ {{2π, 4π}}, two seeds)

ERR ∇²v_x / oracle:

{worst(static, "err_lap_vx")}

ERR ∇v_x / oracle:

{worst(static, "err_grad_vx")}

## Inside the dynamic TGV: the paper's set-up (no shifting), before the breakdown

Every variant breaks down between t = 0.27 and 0.30 s (docs/results.md), so the comparison
covers t = 0.1 and 0.2 s; at t = 0.29 s only the runs that had not stopped yet count (the
oracle there is the best fixed λ still running), and those that did were blowing up.
ERR ∇²v_x / oracle:

{worst(dyn, "err_lap_vx")}

ERR ∇v_x / oracle:

{worst(dyn, "err_grad_vx")}

## Inside the dynamic TGV with PS-A shifting, to t = 1 s

ERR ∇²v_x / oracle (the oracle from the fixed-λ grid run on the same shifted scene):

{worst(shift, "err_lap_vx")}

ERR ∇v_x / oracle:

{worst(shift, "err_grad_vx")}

`kalman` against time (ERR ∇²v_x / oracle):

{per_time(shift, "err_lap_vx", "kalman")}

## Against the full inverse where it is stable

Worst err / err(full inverse) over the output times at which the full inverse is within
{FI_STABLE}× of the oracle (n_points of them):

{against_fi({"kinematic": kin, "held-out": hold, "dynamic (paper)": dyn, "dynamic (shifted)": shift})}

## Verdict

{verdict}
""")


if __name__ == "__main__":
    main(*sys.argv[1:6])
