# Planner preset: Eq. (19) feedback form on the nominal model, no identification - the best
# measured configuration (docs/method.md, planner section: 0.014 deg/s mean |omega0| at
# k_omega = 1, 0.003 deg/s at k_omega = 5 with the computed-torque stand-in controller of
# spacebot plan-compare; with the plain pd controller of default.yaml it is about 1 deg/s).
planner:
  ros__parameters:
    kind: arns
    reading: nominal
    k_omega: 1.0
