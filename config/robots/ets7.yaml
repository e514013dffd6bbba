# ETS-VII's 6-DOF arm (config/robots/ets7.urdf) on its free-floating satellite: layer it on
# the default scenario (docs/robots.md):
#   spacebot-sim -p config/default.yaml -p config/robots/ets7.yaml --duration 5
# What the URDF cannot hold lives here (initial state, payload, per-joint gains and limits);
# every per-joint array has one entry per moving joint of the URDF (6); a preset written for
# the paper's 4 joints takes this file's (below).
/**:
  ros__parameters:
    robot:
      urdf: robots/ets7.urdf
      base: free_flyer
    initial:
      theta: [0.0, 0.5, -1.0, 0.0, 0.5, 0.0]
      theta_dot: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
      base_pose6: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
      # (vx, vy, vz, wx, wy, wz), world axes: the satellite drifts and tumbles at ~1-3 deg/s
      base_twist6: [0.05, 0.02, 0.0, 0.02, -0.01, 0.05]
    run:
      name: ets7
      metrics_window: [1.0, 40.0]  # a 5 s run still has a window

plant:
  ros__parameters:
    payload:
      mode: attached
      mass: 10.0
      com: [0.0, 0.1, 0.0]          # in the end-effector frame (m)
      inertia_xyz: [0.2, 0.2, 0.2]  # principal moments about its CoM (kg m^2)

planner:
  ros__parameters:
    kind: hold
    # ARNS's null-space drift (rad/s per joint): 1 rad/s saturates the joints of this arm
    xi_dot: [0.3, 0.3, 0.3, 0.3, 0.3, 0.3]
    # ARNS's command within this arm's budget (docs/method.md §7.5), whichever planner preset
    # is layered on top: joint rates within the URDF's velocity limits, and a change of rate
    # whose torque through M* stays within 30 % of the URDF's effort limits
    bound:
      velocity: 1.0
      effort: 0.3

controller:
  ros__parameters:
    scheme: pd
    # critically damped at max(10 rad/s, sqrt(400 / M_jj)) with M_jj = 1 / (M^-1)_jj at the
    # initial configuration (55.9, 23.0, 4.9, 2.4, 1.2, 0.25 kg m^2)
    pd:
      kp: [5600.0, 2300.0, 500.0, 400.0, 400.0, 400.0]
      kd: [1100.0, 460.0, 99.0, 62.0, 43.0, 20.0]
    torque_limit: [100.0, 100.0, 100.0, 100.0, 100.0, 100.0]  # URDF effort
    gains:
      K: [250.0, 250.0, 250.0, 250.0, 250.0, 250.0]
      Lambda: [2.0, 2.0, 2.0, 2.0, 2.0, 2.0]
    robust:
      E_max: [2.0, 2.0, 2.0, 2.0, 2.0, 2.0]
    # Presets written for the paper's 4-joint robot (config/schemes/*.yaml) take this file's
    # per-joint values above (docs/robots.md, "Presets on a robot of your own"); S5 with the
    # model in the loop wants a larger Lambda than the per-joint laws' (docs/method.md §7.8: 80
    # here, where 40 left j4 and j6 at 0.014 and 0.018 deg RMS on the capture case):
    for_scheme:
      s5_model_pso_elm:
        gains:
          Lambda: [80.0, 80.0, 80.0, 80.0, 80.0, 80.0]
