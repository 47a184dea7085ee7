defaults:
  - base_output
  - _self_
metrics_every: 0.01            # [s] simulated time between metrics.csv rows
output_times: [0.1, 0.2, 0.29, 0.4, 0.5, 0.75, 1.0]   # [s] exact rows + snapshots (.npz)
snapshots: true
diverge_threshold: 1000.0      # [-] relative error above which a run is marked diverged
                               # (docs/metrics.md §6)
