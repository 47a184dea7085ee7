# Kinematic Taylor-Green surrogate (formulation.md §9.1.6): periodic [-1,1]^2, U=1, nu=1e-3,
# dx=0.05 (1600 particles), k=pi, h=1.2 dx, RK4 advection by the exact velocity, dt=1e-3.
name: taylor_green_kinematic
dx: 0.05
h_over_dx: 1.2
U: 1.0
nu: 1.0e-3
k: 3.141592653589793
dt: 1.0e-3
t_end: 1.0
eval_every: 10
output_times: [0.1, 0.2, 0.29, 0.4, 0.5, 0.75, 1.0]
diverge_threshold: 1000.0
