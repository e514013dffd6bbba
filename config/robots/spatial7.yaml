# The 7-DOF SSRMS-type arm of config/robots/spatial7.urdf on its free-floating base: layer it
# on the default scenario (docs/robots.md):
#   spacebot-sim -p config/default.yaml -p config/robots/spatial7.yaml --duration 5
# What the URDF cannot hold lives here (initial state, payload, per-joint gains and limits).
# Every per-joint array has one entry per moving joint of the URDF (7); the loader refuses
# any other length, except that a preset written for the paper's 4 joints takes this file's
# (below). The hold planner, ARNS in 3-D (planner.kind arns: nominal or payload reading), the
# per-joint laws (pd, s0_pd..s4_pso_elm) and S5 (config/schemes/s5_spatial_1khz.yaml, or any
# S5 preset) run a URDF robot; the open-loop RNS and ARNS's theta reading need the paper's
# planar model (docs/robots.md).
/**:
  ros__parameters:
    robot:
      urdf: robots/spatial7.urdf   # relative to the working directory, config/ or the share
      base: free_flyer
    initial:
      # a bent arm: shoulder pitch 0.5, elbow -1.0, wrist pitch 0.5 (rad)
      theta: [0.0, 0.5, 0.0, -1.0, 0.0, 0.5, 0.0]
      theta_dot: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
      # root frame at the origin, level; (vx, vy, vz, wx, wy, wz), world axes. The 10^6 kg
      # base barely notices its arm: a tumble of ~0.2 deg/s about each axis.
      base_pose6: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
      base_twist6: [0.01, 0.005, 0.0, 0.002, -0.001, 0.003]
    run:
      name: spatial7
      metrics_window: [1.0, 40.0]  # a 5 s run still has a window

plant:
  ros__parameters:
    payload:
      mode: attached
      mass: 100.0
      com: [0.0, 0.0, 0.3]          # in the end-effector frame (m)
      inertia_xyz: [5.0, 5.0, 5.0]  # principal moments about its CoM (kg m^2)

planner:
  ros__parameters:
    kind: hold
    # ARNS's null-space drift (rad/s per joint): 1 rad/s saturates the joints of this arm
    xi_dot: [0.3, 0.3, 0.3, 0.3, 0.3, 0.3, 0.3]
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
    # initial configuration (1898, 415, 2312, 1046, 6.6, 7.1, 0.053 kg m^2)
    pd:
      kp: [190000.0, 42000.0, 230000.0, 105000.0, 700.0, 700.0, 400.0]
      kd: [38000.0, 8300.0, 46100.0, 21000.0, 136.0, 141.0, 9.2]
    torque_limit: [1000.0, 1000.0, 1000.0, 1000.0, 1000.0, 1000.0, 1000.0]  # URDF effort
    gains:
      K: [250.0, 250.0, 250.0, 250.0, 250.0, 250.0, 250.0]
      Lambda: [2.0, 2.0, 2.0, 2.0, 2.0, 2.0, 2.0]
    robust:
      E_max: [2.0, 2.0, 2.0, 2.0, 2.0, 2.0, 2.0]
    # Presets written for the paper's 4-joint robot (config/schemes/*.yaml) take this file's
    # per-joint values above (docs/robots.md, "Presets on a robot of your own"); S5 with the
    # model in the loop wants a larger Lambda than the per-joint laws' (docs/method.md §7.7, §7.10:
    # 80 here; 40 left the wrist at 0.0050 deg on the capture case and 0.036 deg with a light object):
    for_scheme:
      s5_model_pso_elm:
        gains:
          Lambda: [80.0, 80.0, 80.0, 80.0, 80.0, 80.0, 80.0]
