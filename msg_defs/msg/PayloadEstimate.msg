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

# A URDF robot with a free-flyer base (robot.urdf, robot.base free_flyer; docs/method.md §7.3):
# all ten inertial parameters the momentum is linear in, about the tip frame's origin in the tip
# frame, in Pinocchio's order (m, m c_x, m c_y, m c_z, I_xx, I_xy, I_yy, I_xz, I_yz, I_zz)
# [kg, kg m, kg m^2]; the planar fields above are their (m, m c_x, m c_y, I_zz). Empty for the
# planar model, whose estimate is the four above.
float64[] parameters
# from parameters: the CoM c = (m c) / m [m] in the tip frame, and the inertia about it,
# I_cm = I_O - m (|c|^2 E - c c^T), row-major 3 x 3 [kg m^2] (empty where parameters is, or
# where m <= 0)
float64[] com
float64[] inertia_cm
