# @package _global_
# Every regularizer at its default options, on whatever scene is selected.
hydra:
  mode: MULTIRUN
  sweeper:
    params:
      regularizer: none,fixed,adaptive,adaptive_paper,tsvd,det_blend,evidence,gcv,conditioning
