# Payload Monte Carlo (issue 13): 200 draws of an unknown captured object, each run with
# every scheme below on the paper's 40 s scenario (Tables 1-2, disturbance on), ARNS payload
# reading, 1 kHz zero-order-hold loop.
#   spacebot sweep config/sweeps/payload_mc.yaml --out sweeps/payload_mc
#   spacebot sweep config/sweeps/payload_mc.yaml --out sweeps/payload_mc --limit 40  # a prefix
# Cases are ordered draw by draw with the schemes innermost, so any prefix (--limit) holds
# every scheme on the same payloads, and a later full run reuses those rows.
sweep:
  name: payload_mc
  base: [config/default.yaml]
  presets:
    - name: s3_robust_elm
      files: [config/planner_arns_payload.yaml, config/schemes/s3_robust_elm_1khz.yaml]
    - name: s4_pso_elm
      files: [config/planner_arns_payload.yaml, config/schemes/s4_pso_elm_1khz.yaml]
    # S5 (issue 11): S4 with the identified payload's model in the controller
    - name: s5_model_pso_elm
      files: [config/planner_arns_payload.yaml, config/schemes/s5_model_pso_elm_1khz.yaml]
  monte_carlo:
    samples: 200
    seed: 2026
    axes:
      plant:payload.mass: {uniform: [5.0, 50.0]}
      plant:payload.offset: {uniform: [0.3, 0.8]}
      # +-50 % about the configured 5 kg m^2 (Table 1)
      plant:payload.inertia: {uniform: [0.5, 1.5], relative: true}
      plant:disturbance.seed: {uniform: [1, 1000000]}
      controller:seed: {uniform: [0, 1000000]}
