# Capture-event scenario (docs/method.md §1, capture): layer over config/default.yaml, e.g.
#   spacebot sim -p config/default.yaml -p config/scenario_capture.yaml
# The robot starts without the payload (so the nominal model is exact) and captures it at
# payload.capture_time in a perfectly inelastic, momentum-conserving merge; the payload spins at
# 0.25 rad/s before the capture (the paper's pre-capture spin). The abrupt change of the inertial
# parameters at t = 10 s is what separates windowed and forgetting identifiers from plain RLS.
# The metrics window starts at the capture: the table reports the post-capture behaviour.
/**:
  ros__parameters:
    run:
      name: capture
      metrics_window: [10.0, 40.0]

plant:
  ros__parameters:
    payload:
      mode: capture
      capture_time: 10.0
      velocity: [0.0, 0.0]
      spin: 0.25
