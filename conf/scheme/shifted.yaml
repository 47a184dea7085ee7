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
# The paper's scheme with PS-A particle shifting (docs/isph.md §7): the particles are moved off
# the flow each step, so the layout stays near the lattice (scene=taylor_green_shifted).
label: shifted
