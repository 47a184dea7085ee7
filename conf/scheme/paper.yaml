defaults:
  - base_isph
  - support: fixed
  - projection: approximate
  - hyperviscosity: none
  - shifting: none
  - reorder: none
  - collision: none
  - integrator: euler
  - _self_
# The paper's scheme (docs/isph.md §1): the isotropic support, the approximate projection (the
# PPE on the SPH(2) Laplacian, BiCGSTAB), no numerical dissipation, no shifting. The dynamic
# Taylor-Green run breaks down at t = 0.26 s with it, as the paper's does (docs/results.md).
label: paper
