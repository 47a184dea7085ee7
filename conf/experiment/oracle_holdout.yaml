# @package _global_
# Issue #9 held-out check: kinematic TGV cases that were not used to choose any default
# (h/dx = 1.3 and 1.35, k = pi and 3 pi), the fixed-lambda grid and the main candidates. Report: python -m analysis report <sweep dir>.
defaults:
  - override /scene: taylor_green_kinematic
study: oracle_holdout
scene:
  t_end: 2.0  # [s]
output:
  output_times: [0.1, 0.2, 0.29, 0.4, 0.5, 0.75, 1.0, 1.5, 2.0]  # [s]
  snapshots: false
hydra:
  mode: MULTIRUN
  sweeper:
    params:
      kernel.h_over_dx: 1.3,1.35  # [-] h / dx
      scene.k: 3.141592653589793,9.42477796076938  # [1/m] pi, 3 pi
      regularizer: none,fixed_lam1e-6,fixed_lam1e-5,fixed_lam1e-4,fixed_lam1e-3,fixed_lam1e-2,fixed_lam1e-1,adaptive_paper,conditioning,kalman,kalman_ungated,evidence_pooled
