# A URDF robot's payload Monte Carlo (issue 24; docs/robots.md, docs/sweep.md): spatial7
# captures, at 10 s, an unknown object drawn in 3-D - none at all in one draw in ten, else
# 1-70.5 kg (up to 20 % of the arm's mass), its CoM 0.1-1 m from the tip frame's origin in any
# direction, the principal moments of a solid box with 0.1-1 m sides, its principal axes in any
# orientation - with S3, S4 and S5 on the 3-D reactionless planner, 40 s, disturbance on.
#   spacebot sweep config/sweeps/urdf_payload_mc.yaml --out sweeps/urdf_payload_mc
#   spacebot sweep config/sweeps/urdf_payload_mc.yaml --out sweeps/urdf_payload_mc --limit 30
# Cases are ordered draw by draw with the schemes innermost, so any prefix (--limit) holds
# every scheme on the same payloads. The presets are the paper robot's and the spatial
# planner's; their per-joint lists give way to spatial7.yaml's (docs/robots.md).
sweep:
  name: urdf_payload_mc
  base: [config/default.yaml, config/robots/spatial7.yaml,
         config/robots/spatial7_capture_target.yaml]
  set:
    run.duration: 40.0
    run.metrics_window: [10.5, 40.0]
    plant:disturbance.enabled: true
  presets:
    - name: s3_robust_elm
      files: [config/planner_arns_spatial.yaml, config/schemes/s3_robust_elm_1khz.yaml]
    - name: s4_pso_elm
      files: [config/planner_arns_spatial.yaml, config/schemes/s4_pso_elm_1khz.yaml]
    - name: s5_model_pso_elm
      files: [config/planner_arns_spatial.yaml, config/schemes/s5_spatial_1khz.yaml]
  monte_carlo:
    samples: 100
    seed: 2024
    axes:
      plant:payload.mode: {choice: [capture, none], weights: [0.9, 0.1]}
      plant:payload.mass: {uniform: [1.0, 70.5]}
      plant:payload.com: {shell: [0.1, 1.0]}
      plant:payload.inertia_xyz: {box: [0.1, 1.0], relative: plant:payload.mass}
      plant:payload.rpy: {rotation: uniform}
      plant:disturbance.seed: {uniform: [1, 1000000]}
      controller:seed: {uniform: [0, 1000000]}
