defaults:
  - base_isph
  - support: deformation
  - projection: orthogonal_gmls
  - hyperviscosity: sph2_8
  - shifting: none
  - reorder: none
  - collision: none
  - integrator: euler
  - _self_
# The scheme that carries the dynamic Taylor-Green run past the paper's breakdown without
# moving a particle (docs/isph.md §1.4): each particle's support follows its deformation, the
# V-orthogonal projection keeps a fourth-degree GMLS divergence zero, and an implicit
# eighth-order hyperviscosity damps the particle noise. The Taylor-Green scene's default.
label: accurate
