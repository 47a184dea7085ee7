defaults:
  - base_regularizer
  - _self_
# The automatic regularization (issue #9, docs/automatic_regularizer.md). rule:
#   kalman (default, the oracle study's winner: the history filter at the kalman options'
#          defaults), paper (seed eq. (9), also regularizer=adaptive_paper),
#   conditioning (lambda from sigma_min(M_i), the best memoryless rule).
# Other keys are the rule's own options, e.g. regularizer.prior_var=0.03 for kalman.
name: adaptive
rule: kalman
