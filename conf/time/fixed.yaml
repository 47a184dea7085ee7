defaults:
  - base_time
  - _self_
mode: fixed
dt: 1.0e-3        # [s] the TG default (docs/isph.md §9.1)
c_cfl: 0.25       # [-] used in cfl mode only
c_visc: 0.125     # [-] used in cfl mode only
