"""Every numerical tolerance of the test suite, with the reason for its value."""

#: Polynomial exactness in f64 (issue #2: <= 1e-10 relative). Round-off of the moment solves
#: grows like kappa(M) * eps; kappa stays below ~1e3 on the SPH(2) tests' layouts (eps =
#: 2.2e-16). The GMLS fits of tests/test_gmls.py reach kappa 2.7e4 (degree 3) and 1.3e6
#: (degree 4, one-sided fits at an open layout's corners), with errors up to 1.8e-12.
EXACT_REL = 1e-10

#: Taichi engine vs the NumPy reference on the same layout: both are f64 with different
#: summation orders and solvers, so they agree to kappa(M) * N_neighbours * eps ~ 1e-11.
REFERENCE_REL = 1e-9

#: Convergence-order slack: observed orders from three resolutions of one seeded layout
#: scatter by about +-0.15 around the asymptotic rate (docs/metrics.md §7.1 table).
SLOPE_TOL = 0.25

#: The GMLS gradient (normal equations, batched LU) against an independent weighted
#: least-squares fit of the same data (NumPy's SVD least squares of sqrt(w) P in physical
#: coordinates): the normal equations square the fit's condition number, so the two agree to
#: kappa(M) * eps. The tested layout (a cubic fit, random non-symmetric frames) has kappa(M)
#: up to ~1e2 (measured 33 with symmetric frames): ~1e-14; 1e-9 leaves margin for kappa up to
#: ~1e6, and a transposed frame, a lost V_j or a wrong monomial is off by 1e-3 or more.
GMLS_REL = 1e-9

#: Kernel normalisation and gradient moments by lattice quadrature (h/dx = 4 and 8): the midpoint rule on a smooth
#: compactly supported kernel is accurate to ~1e-6; 1e-4 leaves margin without hiding a wrong
#: constant (a wrong normalisation is off by >= 1e-2).
QUADRATURE_REL = 1e-4

#: Dense solves vs NumPy on well-conditioned random 6x6 systems (kappa < 1e3).
LINALG_REL = 1e-11
#: A single-precision factor's solve against the exact inverse, in units of cond(A) x f32's
#: machine epsilon: the backward-stable LU's forward error bound is a small multiple of that
#: product (Higham, Accuracy and Stability, ch. 9); 10 leaves room for the ordering's growth
#: (one solve of a random SPD matrix of cond 1e2-1e3 here).
FACTOR_F32_COND_EPS = 10
#: CG's true residual ||b - A x|| / ||b|| after it stops on its recursive one at rtol 1e-12:
#: the two drift apart by rounding, ~eps cond(A) per iteration (Greenbaum 1997), ~1e-13 over
#: the <= 100 iterations of a cond ~1e3 system; 1e-11 is 10x the stopping tolerance, and a
#: preconditioner that broke CG (or a wrong matrix) leaves O(1e-2) or more.
PCG_TRUE_RESIDUAL_REL = 1e-11

#: Lattice H0 at large h/dx vs the isotropic continuum moments (docs/operators.md §5.4): the
#: lattice sum is a midpoint rule, off by 2.4e-4 (2D, h/dx = 6) and 3e-4 (3D, h/dx = 4); at
#: h/dx = 1.2 the lattice is 5e-2 away, so 1e-3 tells the two apart.
CONTINUUM_ABS = 1e-3

#: H0 entries as tabulated to 4 digits in docs/operators.md §5.4 (half a unit of the last).
TABLE_ABS = 6e-5

#: Same run with the particles reordered. Without a pressure solve the operators agree to
#: round-off (the pair sums change order, ~1e-13 relative; 1e-10 leaves margin for a few
#: steps of accumulation). The pressure solve stops at its relative residual rtol = 1e-8 along
#: a different Krylov path, so pressure-dependent metrics agree to ~1e-7 only.
REORDER_ROUNDOFF_REL = 1e-10
REORDER_REL = 1e-6

#: The same, absolute, for the error metrics of a run with a pressure solve. ERR metrics are
#: relative to the exact field's norm, so a change delta of the computed pressure gradient
#: (relative to the exact one) moves err_grad_p by at most delta, however small err_grad_p
#: itself is: at dx = 0.1 it is 0.0018, and the different Krylov path moved it by 4e-9
#: (2.3e-6 of its value, above REORDER_REL). 1e-7 leaves 25x margin; a lost permutation of any
#: particle array changes the metrics by 1e-3 or more.
REORDER_PRESSURE_ABS = 1e-7

#: debug=tiny run of any regularizer (dx = 0.125, k = pi; static: n = 12, k = 2 pi): the
#: full inverse's relative errors there are 0.03-0.13 (err_p the largest), so every error
#: stays below 0.2 on a sound run; a blow-up or a wrong operator is off by far more.
TINY_ERR_MAX = 0.2
#: ... and each regularizer within 1.5x of the full inverse on the same well-conditioned
#: layout (observed <= 1.37x: adaptive_paper's mixed Hessian term on the static layout).
TINY_RATIO = 1.5

#: Golden outputs (tests/golden/, written by scripts/make_golden.py; tests/golden/SOURCE says
#: where). What each tolerance holds across machines was measured, not assumed (issue #37):
#: the files were written on a machine whose NumPy ran its AVX2 kernels; this one has AVX-512,
#: and scripts/machine_variants.py reruns every case here on NumPy's AVX2 and X86_V2 paths,
#: with one and two Taichi and BLAS threads and on a layout nudged by 1e-12 dx (BENCHMARKS.md
#: §26, 2026-12-25). Every comparison is normwise, relative to the column's (the field's)
#: largest value: an entry far below its column's scale (err_grad_p at a late row, a Hessian
#: entry that cancels) is a difference of O(1) terms and carries their rounding. A case of the
#: ``roundoff`` class (every solve in Taichi kernels with a fixed order, or a direct solve)
#: moved from the files by at most 6.8e-14 normwise on any variant (div_u_star_max; elementwise
#: 1.0e-12 in err_grad_p at a row where it is small, which the elementwise 1e-12 of the past
#: admitted only through its absolute floor). The differences do not come from NumPy here:
#: Taichi compiles its kernels for the host CPU, which no variant changes, and they are the
#: same on every variant of this machine. 1e-11 is 150x the worst and still admits nothing a
#: real change of the numerics gives (a change of the pressure solve moves p by >= 1e-8 of its
#: scale, of the operators by >= 1e-3). On one machine a refactor that keeps every sum in its
#: order reproduces the files bit for bit (``make_golden.py --check`` says so).
GOLDEN_REL = 1e-11
GOLDEN_ABS = 1e-14
#: The API cases are compared the same way: an operator output's entry that cancels to far
#: below the field's scale carries the rounding of the large terms it came from (3D
#: evidence_pooled, the Hessian: an entry of 2.4e-3 in a field up to 81 differs by 1.4e-14
#: absolute, 5.8e-12 relative, on the AVX-512 machine), so the floor is GOLDEN_REL x the
#: field's largest entry (8e-10 for that field), still 1e7 below a real change of the
#: operators (>= 1e-2 of the field).
#: ... except a solver's own final relative residual (``*_residual``, ~1e-9): it is
#: ``||b - A p|| / ||b||``, a difference of O(1) terms, so its rounding alone is ~1e-7 relative,
#: and another machine moves it by up to 2.7e-5 while p, u and every error agree to 1e-13
#: (the AVX-512 machine against the AVX2 machine's files, taylor_green__paper__evidence,
#: 2026-12-25; 8.7e-6 between two NumPy/SciPy builds on 2026-12-20). 1e-3 is 37x that; a real
#: change of the solve moves it by O(1).
GOLDEN_RESIDUAL_REL = 1e-3
#: ... and the ``solver`` class: schemes whose iterative solves stop at a tolerance along a
#: path that another machine changes (make_golden.SOLVER_TOLERANCE_SCHEMES). ``accurate``: the
#: orthogonal projection's CG to rtol 1e-10 and the hyperviscosity's to 1e-8, preconditioned by
#: factors of earlier steps (issue #28: another preconditioner stops at another iterate inside
#: the same tolerance; against the files of the code before #28, 566ed0f: velocities and
#: operator errors agree to 6e-12, the pressure to 3e-8, its gradient's error to 8.5e-8, since
#: p = -rho/dt psi/V amplifies psi's 1e-10 by the Schur matrix's conditioning). The free-surface
#: impact schemes (``free_surface_impact``, ``..._sph2``): the dam break's BiCGSTAB to rtol
#: 1e-8 on pressure rows with Dirichlet and wall rows takes 72 iterations with NumPy's AVX-512
#: kernels where it took 76 with AVX2, so the answer moves inside the tolerance: ke by 6e-10,
#: umax by 3.4e-9, dH_median by 1.7e-8 relative (issue #37; they had been compared at 1e-12 and
#: failed on every machine with AVX-512). 1e-6 relative to each column's largest value (a
#: normwise bound: a zero at t = 0 rounds differently) is 10x the worst and still 1e3 below a
#: real change of a scheme (>= 1e-3 in these errors). The iteration counts, residuals and
#: refactor flags are the solvers' own reports, not results: not compared there (their
#: convergence flags are).
GOLDEN_SOLVER_REL = 1e-6
#: ... and the cases rerun on a layout nudged by 1e-12 dx (SPH2_TEST_NUDGE, tests/helpers.py):
#: another layout, so not the same numbers, but a well-posed golden moves by an amount of the
#: order of the nudge times the metric's sensitivity, where a chaotic or ill-posed one jumps.
#: Measured (2026-12-25): <= 1.2e-8 of each column's largest value in every case but three,
#: whose metrics select a discrete candidate: the cavity's ghia_rms_u 9.8e-7 (which particles
#: are near a sampling point), the evidence regularizer's lam_max 2.7e-6 and the accurate
#: scheme's div_u_after 6.6e-8. Compared normwise without the solvers' reports; 1e-5 is 4x the
#: worst and 100x below a real change of the numerics (>= 1e-3).
GOLDEN_NUDGE_REL = 1e-5
#: ... except what a perfect lattice leaves to round-off: ``(regularizer, columns, t)``. The
#: pooled evidence's lambda at t = 0 (the unperturbed lattice, where the data of every particle
#: are alike and MacKay's fixed point is flat) is 0.0226 on the files and 0.0312 on the nudged
#: layout, while every error of the same row moves by < 1e-9: a round-off-determined number,
#: not a result (from the first step on it agrees to 1e-9).
NUDGE_UNDETERMINED = [("evidence_pooled", ("lam_median", "lam_p95", "lam_max"), 0.0)]

#: debug=tiny on the 3D ABC flow (dx = 0.25: 8 particles per period, k dx = pi/4, 512
#: particles): the full inverse's errors at t > 0 are 0.003-0.30 (err_grad_p the largest, then
#: err_p 0.28 and err_grad_vx 0.11), so a sound 3D run stays below 0.4; a blow-up, a wrong
#: dimension or a wrong exact derivative is off by O(1).
TINY_ERR_MAX_3D = 0.4

#: The 8000-particle ABC flow at t = 0 (issue #15's bar): ERR lap u_x below 0.02 (observed
#: 0.0092 on the lattice with h = 1.2 dx).
ABC_LAP_T0_MAX = 0.02

#: The cavity's wall pressure rows (docs/walls.md §2) after a BiCGSTAB solve at rtol = 1e-12:
#: a wall row's residual is at most rtol ||b|| / s (s the fluid rows' mean |diag|), which is
#: ~1e-10 of max |p| on the tiny cavity; 1e-8 leaves margin, while a wrong row (volumes,
#: wall neighbours in the average, a missing row) is off by 1e-3 or more of max |p|.
PPE_WALL_ROWS_REL = 1e-8

#: The AMG-GMRES and the projection's Jacobi-BiCGSTAB solves of one bordered PPE (256
#: particles, 0.3 dx jitter), both at rtol = 1e-12: each pressure is off by at most
#: kappa(A) * 1e-12 (kappa <= 1e3 here; measured 8e-13 of max |p|); 1e-9 leaves margin, while
#: a wrong border (mu, w), sign or matrix entry is off by 1e-3 or more.
PPE_SAME_SOLUTION_REL = 1e-9

#: The orthogonal projection (docs/isph.md §4.7) on a 16 x 16 layout with 30 % jitter, by a
#: sparse direct solve: self-adjointness holds to round-off (measured 1e-16 relative); 1e-9
#: leaves margin, while the oblique projection with the consistent gradient in place of the
#: adjoint of D (projection=exact's P) is off by 0.23 on the same layout.
ORTHOGONAL_ROUNDOFF_REL = 1e-9

#: The same layout, shift 0: D (P u) and P (P u) - P u are at the direct solve's round-off
#: times kappa(S) (measured 2e-15 and 8e-15 of the unprojected values); 1e-8 leaves margin
#: for other BLAS and SuperLU builds.
ORTHOGONAL_IDEMPOTENT_REL = 1e-8

#: The same layout, shift 1e-3: Jacobi-CG to ||r|| <= 1e-10 ||D u*|| against the direct solve.
#: The error of psi is at most kappa(S + eps I) ~ 1e4 times the residual, 1e-6 relative in the
#: worst case (measured 4e-11 of max |P u|); a wrong preconditioner, shift or warm start that
#: changed the system would be off by 1e-3 or more.
ORTHOGONAL_CG_DIRECT_REL = 1e-6

#: A smooth divergence-free field (wavelength 8 dx) moves under P by D's truncation error
#: over sigma_min(D): measured 0.013 relative; bar 0.05. A gradient field of the same
#: wavelength keeps 0.39 of its length (the adjoint gradient is inconsistent on the jittered
#: layout; a consistent pair would leave ~0); bar 0.5 -- a P that kept the field whole (1.0)
#: or doubled its error fails. With the GMLS divergence of degree 4 (docs/operators.md §10): 0.0019
#: and 0.23, under the same bars.
ORTHOGONAL_SOLENOIDAL_MOVE_MAX = 0.05
ORTHOGONAL_GRADIENT_KEPT_MAX = 0.5

#: Hyperviscosity (docs/isph.md §3.1). <S u, w>_V = <u, S w>_V through two CG solves to rtol 1e-10
#: of a system with kappa ~ 1e2 (c L^T V L ~ V): measured 2e-12 of the norms, bar 1e-8; the
#: non-symmetric form (I + c L L)^-1 is off by 3.5e-5 on the same jittered layout.
HV_SELF_ADJOINT_REL = 1e-8

#: Decay rate of sin(2 pi x) on the 32^2 lattice against c k^4 (c k^8 for order 8): off by the
#: square of the SPH(2) Laplacian's truncation error (measured 0.46 % for L, 0.9 % for the
#: order-4 rate, 1.8 % for the order-8 one, L entering four times); 3 % tells it from a wrong
#: power of k or a missing volume (off by factors).
HV_LATTICE_RATE_REL = 3e-2

#: Scale selectivity at c |k|^4 = 1e-3 on the jittered 32^2 layout: the smooth mode keeps
#: 1/(1 + 1e-3) of its norm in exact arithmetic (measured 0.99904; bar 0.998), random particle
#: noise keeps 0.503 of its norm (bar 0.6), and an implicit second-order smoothing (I - c2 L)
#: that damps the mode as much keeps 0.964 of the noise (bar: at least 0.9).
HV_MODE_KEPT_MIN = 0.998
HV_NOISE_KEPT_MAX = 0.6
HV_SECOND_ORDER_NOISE_KEPT_MIN = 0.9
#: Order 8 against order 4 at the same damping of that noise (c8 |k|^8 = 1e-6 keeps 0.503 of
#: it, c4 |k|^4 = 1e-3 0.503): the smooth mode's loss is 1.02e-6 against 9.6e-4 (ratio 1.1e-3);
#: bar 1e-2. The ratio follows from the chosen strengths once the operator is right; what the
#: test checks is that both damp the noise alike (each kept fraction within
#: HV_EQUAL_NOISE_KEPT_ABS of the other) while the mode's loss differs by the ratio: with L in
#: place of L L the noise would keep ~1 (c8 |k|^4 is ~1e-6 at the noise's scales, k ~ pi / dx).
HV_ORDER8_MODE_LOSS_RATIO_MAX = 1e-2
#: the two kept noise fractions above: measured 0.5028 and 0.5031; 0.05 is a tenth of either
HV_EQUAL_NOISE_KEPT_ABS = 0.05

#: The mimetic pair of scripts/projection_pair_study.py: LSMR stopped at atol = btol = 1e-14 on
#: its least-squares conditions; on the 16 x 16 jittered periodic layout the relative residual
#: is 1.4e-12 and the linear moments are exact to 3.5e-12. 1e-10 (as EXACT_REL) leaves round-off
#: room; a pair that misses its conditions (no correction) is off by 0.1-0.4.
MIMETIC_REL = 1e-10

#: A pair stencil's matrix-free products (Taichi, per-row sums in list order) against the same
#: operator assembled and multiplied by SciPy (its own summation order): f64 round-off of sums
#: of ~25-600 terms of order one, ~1e-14 of the result's largest entry; a lost or transposed
#: coefficient is off by order one.
STENCIL_REL = 1e-12

#: The hyperviscosity's matrix-free solve against the assembled Jacobi-CG reference, both to
#: residuals of 1e-13/1e-14 of the right-hand side: the system's condition number (V to V + c
#: K, c chosen so that c K ~ V) is ~1e2, so the two agree to ~1e-11 (measured 7e-14); a lost
#: transpose or wall row is off by order one.
HV_MATRIX_FREE_REL = 1e-10
#: ... and the effect's retried solve (default rtol 1e-8 of ||V u||) against the assembled
#: reference (``smooth``) at 1e-12: the residual bound over a system of condition ~1e2 gives ~1e-6 of max |u| at most;
#: a retry that kept the stale answer is off by the correction itself (~c K u, order 1e-1 here).
HV_RETRY_REL = 1e-6

#: The elliptical drop's ODE (solve_ivp DOP853 at rtol 1e-12) against independent integrations:
#: a fixed-step RK4 of (A, a) at A0 dt = 1e-4 (truncation ~(A0 dt)^4 ~ 1e-16 per unit of
#: A0 t) and the quadrature t(s) = int sqrt(cosh 2s) ds / A0 of the energy first integral
#: (measured 6e-14 relative at t = 0.0076 against both). 1e-10 leaves round-off margin; fourth
#: powers in place of the squares of dA/dt = A^2 (a^2 - b^2)/(a^2 + b^2) move b(0.0076) by 3.7 %
#: (1.8732 against 1.9445), a wrong sign by far more.
ELLIPSE_ODE_REL = 1e-10
#: ... and its invariants (a b = R0^2, A^2 (a^2 + b^2) = 2 A0^2 R0^2, i.e. constant kinetic
#: energy), which the ODE keeps to its tolerance: measured 2.8e-13 relative over A0 t = 10.
ELLIPSE_INVARIANT_REL = 1e-10
#: Against PySPH's exact_solution(0.0076) (pysph/examples/elliptical_drop.py, scipy odeint at
#: its default rtol = 1.49e-8): measured 2.6e-8 relative on a and b, 8.1e-8 on A, 1.2e-7 on p0
#: (p0 ~ A^2 doubles the relative error of A). 5e-7 covers odeint's tolerance; a
#: wrong ODE is off by 1e-2 or more.
ELLIPSE_PYSPH_REL = 5e-7
#: Euler's equations by central differences of the exact fields at t = 0.004 (steps 1e-7 s and
#: 1e-5 m; the fields are linear and quadratic in x, so only the time difference truncates,
#: ~dt^2 A''' |x| / 6 ~ 1e-7 m/s^2, and round-off ~eps |u| / dt ~ 2e-7 m/s^2, against
#: |Du/Dt| ~ 8e3 m/s^2): |Du/Dt + grad p / rho| / max |Du/Dt| measured 1.0e-10, and the same
#: for the kinematic condition of the surface. The bar 1e-6 is far below what dropping A' or a
#: p0 off by 1 % leaves (1e-2 or more).
ELLIPSE_EULER_REL = 1e-6

#: Two digitisations of Martin & Moyce's Figure 3 (PySPH, a = 1.125 in and 2.25 in) against
#: their tabulated n^2 = 2 front (Ocellaris' transcription): max |dZ| measured 0.101 and 0.091
#: (about 3 % of Z; reading a printed plot). 0.12 leaves 20 % margin; the same digitisations
#: with their time divided by sqrt(2) (sqrt(g/a) in place of sqrt(2g/a)) are off by 1.9 and 2.2.
DAM_BREAK_DIGITISED_Z_ABS = 0.12
#: DualSPHysics' "Koshizuka & Oka 1996" tip file, converted with T = t sqrt(2 g / L) (L = 1 m,
#: g = 9.81), against the same table: measured max |dT| = 0.019 and max |dZ| = 0.035 (a
#: digitisation of a replotted figure); bars 0.025 and 0.045, while the time scaled with
#: sqrt(g/L) in place of sqrt(2g/L) would be off by up to 1 in T.
DUALSPHYSICS_T_ABS = 0.025
DUALSPHYSICS_Z_ABS = 0.045
#: PySPH's Koshizuka & Oka experiment: T_k / (sqrt(2 g / 0.146 m) / 30 s) is within 0.037 of
#: the integer k for all 9 points (video frames at 30/s of the 0.146 m column; 29.97/s fits as
#: well, 0.029); bar 0.05 of a frame, while 5 % other rates (28.5/s, 31.5/s) are off by 0.39
#: frames or more and 25/s by 0.49.
KO_FRAME_ABS = 0.05
#: The two digitisations of Buchner's (2002) P1 (PySPH, TrixiParticles): first-peak maxima
#: 0.691 / 0.687, plateau means on [3.3, 5.0] 0.543 / 0.542, second-peak maxima 0.887 / 0.877
#: (p / rho g H): differences 0.004, 0.0015, 0.010; bar 0.02, while a time axis off by sqrt(2)
#: moves the peaks by 1 or more in t sqrt(g/H).
BUCHNER_DIGITISED_ABS = 0.02

#: Free-surface normals (docs/free_surface.md §2): n_i = -L_i <grad 1>_i on a lattice disk's
#: rim points outwards within the jagged rim's own angles (a rim particle's neighbours on the
#: staircase tilt its normal by up to ~25 deg, n . x/|x| >= 0.9 measured 0.93 at dx = R0/20);
#: a normal pointing inwards or along the surface gives <= 0.
FS_DETECT_NORMAL_DOT = 0.8

#: Water at rest in a tank (dam break with tank = 1, dx = 0.05, t = 0.3 s): the spurious
#: speed the free surface's and the walls' truncated supports leave, relative to sqrt(g H)
#: (the collapse's speed scale, 4.4 m/s): measured 0.0021 at 0.3 s and 0.0017 at 1 s
#: (2026-12-22); a missing hydrostatic wall term or a wrong gravity sign sets the column
#: moving at O(0.1-1) of it within 0.1 s.
FS_TANK_U_REL = 0.01

#: Pressure of the tank's fluid below its surface layers against rho g (H - y), relative to
#: the bottom pressure rho g H: p = 0 is set on particles half a spacing below the continuum
#: surface, so the column's pressure is off by up to ~rho g dx / 2 (1.25 % of rho g H at
#: dx = H/40); measured 1.2 % at 0.3 s and 0.9 % at 1 s (2026-12-22).
FS_HYDROSTATIC_P_REL = 0.03

#: The dam break's surge front (scene=dam_break, its default scheme free_surface_impact, dx =
#: L/25) against Koshizuka & Oka's experiment: issue #31's bound, 10 %, applied to the mean
#: relative excess over T = 0.2-2.5, a statistic that holds across machines (issue #37): over
#: 10 trajectories (NumPy's AVX-512 and AVX2 paths, 1e-12 dx nudges; docs/results.md) it lay
#: between +5.8 % and +8.1 %, while the front at T = 2 alone lay between +1.5 % and +14.3 %
#: (the collisions make the run chaotic after T ~ 1.5). An inviscid, frictionless run is ahead
#: of the experiment by 10-13 % at T = 1-1.5, so this is the issue's bound, not a margin.
FS_DAM_FRONT_REL = 0.10
#: ... and the T before which the default dam break (``scene=dam_break`` as it is, its CFL
#: step) does not break down: the 10 trajectories above broke down at T = 2.73 at the earliest
#: (2 of them ended ok at T = 3.1); 2.5 leaves 0.23 (50 ms of the collapse) of margin. It is a
#: bound on this command's trajectories only: with 0.1 % shorter steps (scene.t_end=0.564) the
#: run broke down at T = 2.31 on the AVX-512 machine.
FS_DAM_T_OK = 2.5

#: The elliptical drop's semi-major axis (scene=elliptical_drop with its defaults, dx = 0.025)
#: against Monaghan's exact ellipse at t = 0.0076 s: issue #31's done-when, 1 %. Measured
#: +0.25 % (docs/results.md), so this is the issue's bound, not a margin on the measurement.
FS_DROP_SEMI_MAJOR_REL = 0.01
