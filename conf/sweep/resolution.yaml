# @package _global_
# Resolution sweep for convergence studies (static_disorder: scene.n; Taylor-Green: scene.dx).
defaults:
  - override /scene: static_disorder
hydra:
  mode: MULTIRUN
  sweeper:
    params:
      scene.n: 20,40,80,160  # [particles per axis]
      scene.eps: 0.0,0.3,0.5  # [dx]
