# @package _global_
# Issue #9 oracle study, kinematic family: the kinematic TGV to t = 2 s at two h/dx and two
# wavenumbers, every candidate and the fixed-lambda grid 1e-6..1e-1 (the oracle is the best
# fixed lambda chosen afterwards per time). Report: python -m analysis report <sweep dir>.
defaults:
  - override /scene: taylor_green_kinematic
study: oracle_kinematic
scene:
  t_end: 2.0  # [s]
output:
  output_times: [0.1, 0.2, 0.29, 0.4, 0.5, 0.75, 1.0, 1.5, 2.0]  # [s]
  snapshots: false
hydra:
  mode: MULTIRUN
  sweeper:
    params:
      kernel.h_over_dx: 1.2,1.5  # [-] h / dx
      scene.k: 3.141592653589793,6.283185307179586  # [1/m] pi, 2 pi
      regularizer: none,fixed_lam1e-6,fixed_lam1e-5,fixed_lam1e-4,fixed_lam1e-3,fixed_lam1e-2,fixed_lam1e-1,adaptive_paper,adaptive_operator_prior,conditioning,conditioning_tau0.25,tsvd,kalman,kalman_ungated,evidence,evidence_pooled,gcv,hybrid
