"""SPH(1)/SPH(2) operators (docs/operators.md §§4-6).

How the pieces chain (sections of docs/operators.md), per particle i (``r_ij = r_j - r_i``, ``V_j`` the volume):

1. ``A_i = sum_j V_j grad w_ij (x) r_ij``, ``L_i = A_i^-1``, ``grad~w_ij = L_i grad w_ij``  (§4.1)
2. ``<grad phi>_(1),i = sum_j V_j phi_ij grad~w_ij``                                        (§4.2)
3. ``G_i = sum_k V_k s_ik (x) grad~w_ik``, ``omega_ij = V_j r_ij . grad~w_ij / r_ij^4``,
   ``M_i = sum_j omega_ij s_ij (s_ij - G_i r_ij)^T`` (the paper's H)                         (§5.2)
4. ``y_i = 2 sum_j omega_ij (phi_ij - r_ij . <grad phi>_(1),i) s_ij``                        (§5.1)
5. ``x_i = R_i y_i`` with ``R_i`` from the regularizer (``M_i^-1`` for ``none``)             (docs/regularizers.md)
6. ``<grad phi>_(2),i = <grad phi>_(1),i - G_i^T x_i / 2``; ``lap = c . x_i``                (§6.1-6.2)

Steps 1, 3 and the solve operator of step 5 depend on the layout only and are computed once
per layout (:class:`~taichi_sph2.operators.sph2.SPH2Engine`); steps 2, 4, 5, 6 run per field.
:mod:`~taichi_sph2.operators.reference` is an independent vectorised NumPy implementation used
as the test oracle and to compute the lattice operator ``H0``.
"""
