# The planner's estimate of the captured payload, for the identified-model controller (S5).
# One message per control step, stamped with the state it was identified from (the controller
# pairs it with that state in lockstep; in realtime it uses the newest one).
# Inertial parameters are the linear ones the momentum is linear in (docs/method.md §3.4):
# about joint n's axis, in link n's joint frame.

std_msgs/Header header

# m [kg]
float64 mass
# m * c = (m c_x, m c_y) [kg m], c the payload CoM in link n's joint frame
float64[2] first_moment
# J = I_cm + m |c|^2 [kg m^2], the z-inertia about joint n's axis
float64 inertia
# true: past the warm-up, enough data, and physical (m > 0, I_cm > 0); the controller ignores
# an invalid estimate (nominal model until the first valid one, then the last valid one)
bool valid
# trace(PN) of the identifier that produced it (Eq. 18)
float64 trace_pn
