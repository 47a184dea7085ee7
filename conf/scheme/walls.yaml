defaults:
  - base_isph
  - support: fixed
  - projection: approximate
  - hyperviscosity: none
  - shifting: ps_a
  - reorder: none
  - collision: none
  - integrator: euler
  - _self_
# Flows with wall particles (the lid-driven cavity, docs/walls.md): the paper's projection with
# the PPE by AMG-preconditioned GMRES (2.3x faster than Jacobi-BiCGSTAB there, docs/walls.md
# §5.2) and PS-A shifting of the fluid (without it the lid packs the top row into the
# corner, docs/walls.md §3). The wall velocity comes with the scene's wall particles.
label: walls
projection:
  solver: amg       # AMG-preconditioned GMRES (docs/isph.md §4.3)
  maxiter: 1000     # [iterations]
