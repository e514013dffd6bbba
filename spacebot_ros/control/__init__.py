"""Control: joint torque laws; PD (S0) and the per-joint robust adaptive law (Eqs. 20-31).

``joint_control`` is the per-joint law with its networks (``networks``: ELM, RBF) and PSO
(``pso``, Eqs. 27-28); ``adaptive`` builds the schemes S1-S4; ``tracking`` is computed torque.
"""
