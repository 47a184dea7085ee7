defaults:
  - base_hyperviscosity
  - _self_
# The paper's scheme: no numerical dissipation besides the scene's viscosity.
name: none
