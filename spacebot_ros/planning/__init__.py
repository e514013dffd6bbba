"""Planning: reference joint motions; RNS (Eqs. 13-16) and adaptive RNS (feedback form, Eq. 19).

``hold`` is the arm-held baseline, ``rns`` the pseudo-inverse, integrator and open-loop RNS,
``arns`` the planner that takes a-hat from an identification reading (nominal, theta, payload).
"""
