# S2 (Scheme 2): PD + ELM adaptive term, l = 60 sigmoid nodes (Eqs. 22-26);
# the 1 kHz digital loop: torque held over each 1 ms step (what the node graph runs).
# Layer over the scenario: spacebot sim -p config/default.yaml [-p <planner file>] \
#     -p config/schemes/s2_elm_1khz.yaml
# Only controller and coupling keys: the planner and the plant come from the files below.
# K = 400: the largest round K with a stated margin. Measured on the paper scenario
# (40 s, disturbance on): S3 is stable at K = 550 and unstable at K = 600 (S0 PD only
# stays stable to K >= 700; the network's dependence on e, ed adds loop gain). K = 400
# is 1.5x below the first unstable K (3.5 dB); theory: zoh needs K * lambda_max * dt < 2
# with lambda_max = 2.7 (effective M_ii), K < 740 for the PD part alone.
/**:
  ros__parameters:
    run:
      name: s2_elm_1khz
      coupling: zoh
      # the planner one step ahead (its answer to state k serves step k+1, q_d advanced by
      # dt qdot_d): the torque path is plant -> controller -> plant (docs/graph.md)
      pipeline_planner: true

plant:
  ros__parameters:
    integrator:
      substeps: 1

controller:
  ros__parameters:
    scheme: s2_elm
    # M_ii from the nominal model: 1 / (M_nom^-1)_ii (docs/method.md §4.2)
    mii: effective
    gains:
      K: [400.0, 400.0, 400.0, 400.0]
      Lambda: [2.0, 2.0, 2.0, 2.0]
    # the planner's low-passed qdd_d (planner qdd.mode: filtered) is fed forward and into
    # the network input; with qdd.mode raw this must be false (docs/method.md §3.3, the q̈_d pitfall)
    use_qdd_d: true
    # N m; only the first ~0.1 s (qdot_d(0) != thetadot(0)) reaches it on the paper scenario
    torque_limit: [500.0, 500.0, 500.0, 500.0]
    seed: 0
    adaptive:
      hidden_nodes: 60
      # inputs divided by (2 rad/s^2, 1 rad/s, pi rad, 0.01 rad, 0.05 rad/s): with the paper's
      # raw inputs the features cannot see e (docs/method.md §4.3)
      input_scaling: scaled
      gamma: 100.0
      # sigma-modification: without it the four per-joint laws, coupled through the arm,
      # drift (|beta| grows without bound and the loop diverges after 15-20 s)
      leakage: 0.5
