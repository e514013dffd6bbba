# Planner preset: Eq. (19) with a from the model rebuilt from the payload's inertial parameters,
# identified with P0 and L0 from linear and angular momentum conservation by SW-RLS.
#   spacebot sim -p config/default.yaml -p config/scenario_capture.yaml \
#                -p config/planner_arns_payload.yaml
planner:
  ros__parameters:
    kind: arns
    reading: payload
    k_omega: 1.0
    identifier:
      kind: sw_rls
      window: 200
    payload:
      delta: 1000000.0
