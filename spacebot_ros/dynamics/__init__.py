"""Dynamics: the free-floating robot (Table 1) on Pinocchio, the plant, the capture, momentum.

Holds the dynamics of Eqs. (1)-(2) and the momentum of Eqs. (10)-(12) (P, L and the momentum
map H_omega, H_omega_phi), which identification and planning both build on.
"""
