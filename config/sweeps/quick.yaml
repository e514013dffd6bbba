# Quick sweep (issue 13; used by test/test_sweep.py): 8 cases x 5 s.
#   spacebot sweep config/sweeps/quick.yaml --out sweeps/quick --workers 2
# S0 (PD) and S4 (the proposed PSO-ELM) under the ARNS payload reading, two payload masses
# (grid) x two Monte Carlo draws of the payload offset and disturbance seed.
sweep:
  name: quick
  base: [config/default.yaml]
  set:
    run.duration: 5.0
    run.metrics_window: [1.0, 5.0]
  presets:
    - name: s0_pd
      files: [config/planner_arns_payload.yaml, config/schemes/s0_pd_1khz.yaml]
    - name: s4_pso_elm
      files: [config/planner_arns_payload.yaml, config/schemes/s4_pso_elm_1khz.yaml]
  grid:
    plant:payload.mass: {values: [10.0, 40.0]}
  monte_carlo:
    samples: 2
    seed: 7
    axes:
      plant:payload.offset: {uniform: [0.3, 0.8]}
      plant:disturbance.seed: {uniform: [1, 100000]}
