defaults:
  - base_regularizer
  - _self_
name: kalman
variant: decoupled # decoupled (Q = q dt Gamma^-1) | literal (Q = alpha^-1 I, the seed)
alpha: 1.0e-2
q: 1.0
prior_var: 0.01   # with q: only q*dt/prior_var matters (oracle study, issue #9)
r_min: 1.0e-12
p0: 1.0e-6
tau: 0.3          # conditioning gate of r_k (.inf: off, the seed); see kalman.py
