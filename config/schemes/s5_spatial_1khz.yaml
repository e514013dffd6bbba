# S5, "identified-model PSO-ELM", on a free-flyer URDF robot (config/robots/spatial7.yaml,
# ets7.yaml): tau = M*_hat [qdd_d - (K + Lambda) ed - K Lambda e + u_A + u_R] + c*_hat, with M*_hat,
# c*_hat the joint-space dynamics of the URDF robot (its six base rows eliminated) plus the spatial
# planner's ten identified payload parameters on the tip link (dynamics/spatial_joint.py;
# docs/method.md §7, "S5 on the spatial model"), in the simulator and the node graph alike. Layer
# it after the spatial planner preset, e.g. the target case:
#   spacebot-sim -p config/default.yaml -p config/robots/spatial7.yaml \
#       -p config/robots/spatial7_capture_target.yaml -p config/planner_arns_spatial.yaml \
#       -p config/schemes/s5_spatial_1khz.yaml --duration 40
# No per-joint values here: K, Lambda, E_max and the torque limits are the robot file's, Lambda
# its for_scheme.s5_model_pso_elm value (80 on spatial7 and ETS-VII, against S4's 2). With the
# model in the loop the error poles are -K and -Lambda on every joint alike (no M_ii in them),
# and the wrist (spatial7's j7, 0.053 kg m^2) keeps its residual 1/Lambda smaller: 2.5 s of the
# capture case gave j7 0.28 / 0.0096 / 0.0056 deg RMS at Lambda 2 / 20 / 40 (K 250), 40 s of it
# 0.0050 / 0.0026 deg at 40 / 80 (docs/method.md §7.10); K 400
# saturates more, no better.
/**:
  ros__parameters:
    run:
      name: s5_spatial_1khz

controller:
  ros__parameters:
    scheme: s5_model_pso_elm
    model:
      networks: pso_elm
      # no Lambda schedule on the estimated mass (the planar §6 case): one Lambda throughout
      light_lambda: 0.0
      freeze_when_saturated: true
    # robust.E_max (the robot file's): the bound on D = M*^-1 d (rad/s^2) for the robot without
    # payload, scaled by M*_nom,ii / M*_hat,ii once an estimate is in (control/model_based.py,
    # robust_scale)
