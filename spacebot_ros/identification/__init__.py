"""Identification: the RLS family (RLS, forgetting RLS, SW-RLS; Eqs. 17-18a/b) and its readings.

``rls`` holds the identifiers, ``theta`` the paper's Theta = [c; a] regression (Eq. 17), and
``payload`` the payload's inertial parameters from momentum conservation (Eqs. 5-7).
"""
