defaults:
  - cpu
  - _self_
arch: cuda
