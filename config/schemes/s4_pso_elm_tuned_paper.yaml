# TUNED DECENTRALIZED S4 (issue 11): the best law found without a model term - per-joint PSO-ELM
# with the diagonal free-floating M_ii, Lambda = 20, continuous coupling, 10 RK4 substeps. Not
# the paper's reading (S1-S4 presets are): it shows what a decentralized law can and cannot do.
# The rest as S4 (Scheme 4): S3 + PSO of the ELM input weights (Eqs. 27-28);
# the paper's setting: continuous-time law inside the integrator (Simulink-like).
# Layer over the scenario: spacebot sim -p config/default.yaml [-p <planner file>] \
#     -p config/schemes/s4_pso_elm_paper.yaml
# Only controller and coupling keys: the planner and the plant come from the files below.
# K = 500 (Table 2). run.coupling continuous: the law and beta are evaluated at every RK4
# stage. RK4 is stable while K * lambda_max * dt / substeps <= 2.785, lambda_max =
# max eig(M_true^-1 diag(M_ii)) over the run: 2.7 with the effective M_ii on the paper
# scenario (docs/method.md §4.4, the K study), i.e. 1.35 / substeps; 2 substeps give a
# factor 4 margin. (With mii: diagonal lambda_max reaches 41: it needs >= 8, use 10.)
/**:
  ros__parameters:
    run:
      name: s4_pso_elm_tuned_paper
      coupling: continuous

plant:
  ros__parameters:
    integrator:
      substeps: 10

controller:
  ros__parameters:
    scheme: s4_pso_elm
    # M_ii from the nominal model: 1 / (M_nom^-1)_ii (docs/method.md §4.2)
    mii: diagonal
    gains:
      K: [500.0, 500.0, 500.0, 500.0]
      Lambda: [20.0, 20.0, 20.0, 20.0]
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
    robust:
      # E_max = epsilon_i = 2 (Table 2) with a boundary layer phi on r
      kind: boundary
      E_max: [2.0, 2.0, 2.0, 2.0]
      phi: 0.05
    pso:
      # Table 2: w = 2, c1 = c2 = 0.2, S and V clamped to +-1 (pins the swarm to the clamps)
      preset: paper
      particles: 20
      s_max: 1.0
      # one iteration a second: ~9 ms each, 1 % of the loop (bench/bench_schemes.py)
      period: 1000
      window: 150
      ridge: 0.001
      margin: 0.0
      refresh_pbest: true
      dhat_filter_tau: 0.005
