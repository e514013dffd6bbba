# Default scenario: the paper's post-capture case (Tables 1 and 2, Section 6).
# ROS 2 parameter file: loadable with `--ros-args --params-file config/default.yaml`.
# Every key is typed and ranged in spacebot_ros/params/schema.py; write doubles with a decimal
# point (ROS 2 parameters are typed).
/**:
  ros__parameters:
    robot:
      base: {mass: 500.0, inertia: 500.0, joint1_offset: 0.4}
      links:
        mass: [10.0, 10.0, 10.0, 10.0]
        inertia: [0.5, 0.5, 0.5, 0.5]
        a: [0.25, 0.25, 0.25, 0.25]
        b: [0.25, 0.25, 0.25, 0.25]
      joint_names: [j1, j2, j3, j4]
    initial:
      base_position: [0.0, 0.0]
      alpha: 0.0
      base_velocity: [0.5, 0.2]
      omega0: 0.1
      theta: [0.0, 1.5707963267948966, 0.0, -1.5707963267948966]
      theta_dot: [0.0, 0.0, 0.0, 0.0]
    run:
      name: default
      dt: 0.001
      duration: 40.0
      mode: lockstep
      metrics_window: [5.0, 40.0]

plant:
  ros__parameters:
    payload:
      mode: attached
      mass: 20.0
      inertia: 5.0
      offset: 0.5
    disturbance:
      enabled: true
      coulomb: 0.8
      sine_amplitude: 5.0
      sine_frequency: 10.0
      random_amplitude: 2.0
      seed: 1
    integrator:
      substeps: 1

planner:
  ros__parameters:
    kind: hold

controller:
  ros__parameters:
    scheme: pd
    pd:
      kp: [400.0, 400.0, 400.0, 400.0]
      kd: [80.0, 80.0, 80.0, 80.0]
    torque_limit: [200.0, 200.0, 200.0, 200.0]
