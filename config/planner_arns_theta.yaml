# Planner preset: the paper's adaptive reactionless planner (section 3.1) - Eq. (19) with Theta =
# [c; a] identified by SW-RLS (Eq. 18) from omega0 = c - a^T thetadot. Layer over default.yaml:
#   spacebot sim -p config/default.yaml -p config/planner_arns_theta.yaml
# Window u = 200 steps: see docs/method.md (planner section) for the sensitivity table.
planner:
  ros__parameters:
    kind: arns
    reading: theta
    xi_dot: [1.0, 1.0, 1.0, 1.0]
    k_omega: 1.0
    identifier:
      kind: sw_rls
      window: 200
      delta: 1.2
