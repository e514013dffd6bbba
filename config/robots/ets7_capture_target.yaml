# The target case on ETS-VII's 6-DOF arm (docs/method.md §7.8), as spatial7_capture_target.yaml
# is on the 7-DOF arm: layer it on ets7.yaml and the planner and scheme presets, e.g.
#   spacebot-sim -p config/default.yaml -p config/robots/ets7.yaml \
#       -p config/robots/ets7_capture_target.yaml -p config/planner_arns_spatial.yaml \
#       -p config/schemes/s5_spatial_1khz.yaml --duration 40 --set run.metrics_window=[10.5,40.0]
# The arm captures, at 10 s, an object of 20 % of its own mass: the links of ets7.urdf sum to
# 35.01 + 22.45 + 21.89 + 16.54 + 26.0 + 18.49 = 140.38 kg, so 28.08 kg; its CoM off every axis
# of the tip frame; principal moments of a solid box 0.4 x 0.3 x 0.5 m of that mass
# (m (b^2 + c^2) / 12: 0.796, 0.959, 0.585 kg m^2). Only the plant knows it.
/**:
  ros__parameters:
    initial:
      # the targets are for a base still in rotation (ets7.yaml's 3 deg/s tumble is beyond what
      # a 0.1 rad/s arm can cancel, docs/method.md §7.5); its linear drift kept
      base_twist6: [0.05, 0.02, 0.0, 0.0, 0.0, 0.0]
    run:
      name: ets7_capture_target

plant:
  ros__parameters:
    payload:
      mode: capture
      capture_time: 10.0
      mass: 28.08
      com: [0.05, -0.05, 0.15]           # in the end-effector frame (m)
      inertia_xyz: [0.796, 0.959, 0.585]  # principal moments about its CoM (kg m^2)
      twist6: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]  # at rest before the capture

planner:
  ros__parameters:
    # the capture changes the momentum by ~m |v_tip|; noise-free, the a priori linear-momentum
    # residual is ~1e-9 kg m/s before it
    estimate:
      reset_residual: 1.0
