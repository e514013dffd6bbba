# Per-joint PSO state of the PSO-ELM controller (spec section 5; paper Eqs. 27-28).
# Fitness: windowed regularized least-squares residual of the measured uncertainty
# D'_i = ddtheta_i - tau_i / M_ii (Eq. 21) explained by a particle's ELM features,
# mean square [(rad/s^2)^2]; lower is better. One entry per joint, j1..jn.

std_msgs/Header header

# Best fitness found by the swarm (global best g_best, Eq. 27) [(rad/s^2)^2].
float64[] best_fitness
# Fitness of the hidden-layer parameters (A_i, b_i) currently in use [(rad/s^2)^2].
float64[] fitness_in_use
# How many times a better particle has been adopted into the controller.
uint64[] adopted_count
# PSO iteration counter (number of PSO periods run so far).
uint64 iteration
