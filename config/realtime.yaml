# Realtime preset: the wall-clock 1 kHz loop on two cores (docs/graph.md, "The critical path
# at 1 kHz"). Layer it last, and give the loop a real-time priority:
#   spacebot-bringup -p config/default.yaml -p config/planner_arns_payload.yaml \
#       -p config/schemes/s5_model_pso_elm_1khz.yaml -p config/realtime.yaml --priority 80
# The torque's loop stays at 1 kHz; the planner (and its identification) runs at 250 Hz, its
# answer carried forward over the 4 steps it serves (run.planner_every). Measured here
# (bench/bench_batches.py, 10 s, recorder and viewer on): ARNS payload + S5, 97 % fresh steps,
# the tables within 3 % of the lockstep run of the same files. The planner's windows count its
# own samples: identifier.window 2000 spans 8 s at 250 Hz.
/**:
  ros__parameters:
    run:
      mode: realtime
      planner_every: 4
