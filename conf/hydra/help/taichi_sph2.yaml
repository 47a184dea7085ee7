# `python -m taichi_sph2 --help`: what the program does, its groups and examples. The option
# lists are checked against conf/ by tests/test_packaging.py (a new option must be listed here).
app_name: taichi_sph2
header: |
  taichi_sph2: higher-order SPH (SPH(2)) with regularized moment-matrix inverses.

  Runs one scene (by default the paper's dynamic Taylor-Green vortex: periodic [-1,1]^2,
  U = 1 m/s, nu = 1e-3 m^2/s, dx = 0.05 m, no shifting, unregularized full inverse, to t = 1 s,
  with the scheme that carries it past the layout's geometric limit: support=deformation,
  projection=orthogonal_gmls, hyperviscosity=sph2_8) and writes runs/<scene>/<timestamp>/ with
  metrics.csv, snapshots/, pipeline.json and result.json. The paper's own scheme, which breaks
  down at t = 0.26 s: support=fixed projection=approximate hyperviscosity=none.
  Report on run directories with `taichi-sph2-report DIR` (or `python -m analysis report DIR`
  from a checkout).
  Exit code: 0 ok, 1 failed, 2 invalid config or reused run dir, 3 diverged, 130 interrupted;
  a sweep (-m): 0 if every run is ok, 130 if one was interrupted, else 1 (after a summary).
footer: |
  Examples:
    python -m taichi_sph2                                    # the paper's experiment
    python -m taichi_sph2 regularizer=adaptive               # the automatic regularizer
    python -m taichi_sph2 -m regularizer=none,fixed,adaptive_paper,adaptive
    python -m taichi_sph2 -m regularizer=fixed regularizer.lam=1e-6,1e-4,1e-2
    python -m taichi_sph2 experiment=paper_tgv               # the paper's comparison (sweep)
    python -m taichi_sph2 support=fixed projection=approximate hyperviscosity=none  # its scheme
    python -m taichi_sph2 scene=static_disorder scene.eps=0.5 debug=tiny
    python -m taichi_sph2 scene=cavity scene.re=100 time=cfl  # lid-driven cavity vs Ghia
    python -m taichi_sph2 --cfg job                          # print the composed config

  Documentation: docs/ in the source tree (docs/index.md). Hydra's own flags: --hydra-help.
template: |
  ${hydra.help.header}
  == Groups (group=option) ==
    scene        what is simulated and which effects run:
                 taylor_green (default), taylor_green_kinematic, taylor_green_shifted,
                 static_disorder, abc_flow, abc_flow_kinematic (3D), cavity (lid-driven,
                 walls; against Ghia et al. 1982)
    regularizer  the moment-matrix inverse:
                 none (default), fixed, fixed_lam1e-1 ... fixed_lam1e-6, adaptive,
                 adaptive_paper, adaptive_operator_prior, kalman, kalman_ungated, tsvd,
                 det_blend, evidence, evidence_pooled, gcv, conditioning,
                 conditioning_tau0.25, hybrid
    kernel       smoothing kernel and h/dx: wendland_c2 (default), wendland_c4,
                 cubic_spline, quintic_spline
    (support, projection and hyperviscosity: scene=taylor_green chooses deformation,
     orthogonal_gmls and sph2_8; every other scene the defaults named below)
    support      each particle's kernel support: fixed (default, radius 2h), deformation
                 (an ellipse from the tracked stretch), layout (an ellipse that keeps
                 M close to the lattice's H0)
    projection   the pressure Poisson operator: approximate (default, the SPH(2)
                 Laplacian), exact (K = D G, the step's own divergence of its gradient),
                 orthogonal (the nearest field the SPH(2) divergence calls divergence-free;
                 projection.solver=cg (default) or direct; projection.divergence=gmls: a
                 higher-order divergence, projection.gmls_order, projection.gmls_support),
                 orthogonal_gmls (orthogonal with projection.divergence=gmls)
    hyperviscosity  numerical dissipation after the viscous predictor: none (default), sph2
                 (order 4: (V + dt nu4 L^T V L) u** = V u*, hyperviscosity.nu4), sph2_8
                 (order 8: L L in place of L, hyperviscosity.nu8)
    time         time step: fixed (default, dt = 1e-3 s), cfl
    output       metrics cadence, output times, snapshot formats (npz, vtu, xdmf) and
                 cadence, checkpoints: default
    objective    what a run returns to a sweeper (hydra/sweeper=optuna): default
    runtime      Taichi backend: cpu (default, f64), cuda
    neighbors    neighbour search: cell_list (default)
    experiment   named studies (sweeps): paper_tgv, paper_tgv_kinematic, dynamic_support,
                 dynamic_hyperviscosity, oracle_kinematic, oracle_holdout, oracle_static, abc_kinematic, abc_dynamic (3D),
                 tune_fixed_lambda (Optuna), cavity_ghia (Re 100/1000, two resolutions)
    sweep        ready-made sweeps: lambda, regularizers, resolution
    debug        small fast runs: tiny
    debug_scene  each scene's debug=tiny sizes (chosen with debug=tiny): tiny_taylor_green,
                 tiny_taylor_green_kinematic, tiny_taylor_green_shifted, tiny_static_disorder,
                 tiny_abc_flow, tiny_abc_flow_kinematic, tiny_cavity
    launcher     where sweeps run: joblib, submitit_local, slurm, ray

  == Settings (key=value) ==
  Any key of the composed config below can be overridden, e.g. scene.dx=0.025.
  output.format=[npz,vtu]       snapshots ParaView opens (snapshots/particles.pvd)
  output.checkpoint_every=0.1   checkpoints every 0.1 s of simulated time
  restart=RUN_DIR|auto          continue a run from its latest checkpoint, in its directory
  objective.metric=err_lap_vx objective.t=0.5 objective.reduce=max

  $CONFIG
  ${hydra.help.footer}
