# Online identifier state of the reactionless planner (spec section 4; paper Eqs. 16-18).
# One message per identifier update. Units of theta_hat and of the residuals depend on
# `reading`: for "theta" they are those of the regression omega0 = c - a^T * dtheta
# (Eq. 17: residuals in rad/s); for "payload" theta_hat holds (m [kg], m*c_x, m*c_y [kg*m],
# I [kg*m^2], P0 [kg*m/s], L0 [kg*m^2/s]) and the residuals are momentum errors.

std_msgs/Header header

# Identifier kind: "rls" | "rls_forgetting" | "sw_rls" (Eq. 18a/18b) | other name.
string kind
# What is identified: "theta" (Theta = [K1 K2 K3], Eq. 16) or "payload" (inertial params).
string reading

# Estimate Theta_hat(k), flattened row-major: element (i, j) is theta_hat[i * cols + j].
float64[] theta_hat
uint32 rows
uint32 cols

# eps1: a priori residual Phi(k+1) - Psi(k+1)^T Theta_hat(k) (Eq. 18a), one per output.
float64[] eps1
# eps2: a posteriori residual on the sample leaving the window (Eq. 18b); empty if none.
float64[] eps2

# trace(PN): PN is the inverse autocorrelation matrix, PN(0) = delta * I (Eq. 18).
float64 trace_pn
# Samples absorbed so far (SW-RLS: the window holds min(n_samples, u) of them).
uint64 n_samples
