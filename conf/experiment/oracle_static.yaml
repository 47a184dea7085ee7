# @package _global_
# Issue #9 oracle study, static family: frozen disordered layouts (eps 0.1..0.5), two smooth
# fields, two seeds; same candidates and fixed-lambda grid as oracle_kinematic.
defaults:
  - override /scene: static_disorder
study: oracle_static
output:
  snapshots: false
hydra:
  mode: MULTIRUN
  sweeper:
    params:
      scene.eps: 0.1,0.3,0.5  # [dx] perturbation amplitude
      scene.k: 6.283185307179586,12.566370614359172  # [1/m] 2 pi, 4 pi
      scene.seed: 0,1  # [-] layout seeds
      regularizer: none,fixed_lam1e-6,fixed_lam1e-5,fixed_lam1e-4,fixed_lam1e-3,fixed_lam1e-2,fixed_lam1e-1,adaptive_paper,adaptive_operator_prior,conditioning,conditioning_tau0.25,tsvd,kalman,evidence,evidence_pooled,gcv,hybrid
