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
# Flows with a free surface (docs/free_surface.md): the paper's projection with p = 0 on the
# free-surface particles (the smallest eigenvalue of the renormalization matrix and a scan
# region, Marrone et al. 2010), gravity from the scene, walls from its wall particles. The
# pressure path is first order (SPH(1) divergence and pressure gradient, the classical
# Laplacian): the SPH(2) operators' full inverse does not survive the surface without a
# regularizer (docs/free_surface.md §6; scheme=free_surface_sph2 keeps them, with the
# regularizer acting on them).
label: free_surface
correction_gradient: sph1   # the pressure gradient of the correction step
surface_isolated: 0.0       # [-] lambda_min(A_i) / a_0 at or below it: surface without a scan
surface_interior: 0.75      # [-] above it: interior; at or below: the scan region decides
projection:
  divergence: sph1
  laplacian: classical
  maxiter: 1000             # [iterations]
