# Momentum of the whole free-floating system, base + arm + payload (spec section 3; Fig. 6).
# Planar: with no disturbance and no friction, P and both L are conserved.

std_msgs/Header header

# Linear momentum P in the inertial frame [kg*m/s].
float64 p_x
float64 p_y
# Angular momentum about the system centre of mass, z component [kg*m^2/s].
float64 l_com
# Angular momentum about the inertial origin, z component [kg*m^2/s].
float64 l_origin
# System centre of mass r_g in the inertial frame [m].
float64 com_x
float64 com_y
# Simulation time t [s] (same instant as header.stamp, kept as a plain number).
float64 t
