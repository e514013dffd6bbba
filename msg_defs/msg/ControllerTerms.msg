# Per-joint terms of the robust adaptive controller (spec section 5; paper Eqs. 8, 20-31).
# Every array has one entry per joint, in joint order j1..jn. The control law is
# tau_i = M_ii * (tau_pd + tau_a + tau_r) (Eq. 20/31), so the three terms are accelerations.

std_msgs/Header header

# e = q - q_d, joint position tracking error (Eq. 8) [rad].
float64[] e
# r = de + Lambda * e, filtered tracking error (Eq. 8) [rad/s].
float64[] r
# tau_PD = ddq_r - K * r, PD / feedforward term [rad/s^2].
float64[] tau_pd
# tau_A = -h^T * beta_hat, adaptive ELM / RBF term (Eqs. 22-26) [rad/s^2].
float64[] tau_a
# tau_R = -E_max * sign(r) or boundary-layer sat(r / phi), robust term (Eq. 30) [rad/s^2].
float64[] tau_r
# tau_cmd: torque sent to the plant after M_ii scaling and saturation [N*m].
float64[] tau_cmd
# |beta_hat|, Euclidean norm of the output weights of each joint's network [rad/s^2].
float64[] beta_norm
# True where tau_cmd was clipped to the torque limit this step.
bool[] saturated
# Total number of clipped joint-steps since start.
uint64 saturation_count
