"""The plant conserves momentum, captures inelastically, and its disturbance is reproducible."""

import numpy as np

from spacebot_ros.dynamics.plant import JointDisturbance, Plant


def _plant(params, **plant_overrides):
    return Plant(params.with_overrides({"plant": plant_overrides}).node("plant"))


def _relative_drift(m0, m1):
    return {
        "P": float(np.linalg.norm(m1.linear - m0.linear) / np.linalg.norm(m0.linear)),
        "L_cm": abs(m1.angular_cm - m0.angular_cm) / abs(m0.angular_cm),
        "L_origin": abs(m1.angular_origin - m0.angular_origin) / abs(m0.angular_origin),
    }


def test_momentum_is_conserved_over_40s_with_zero_torque(default_params):
    plant = _plant(default_params, **{"disturbance.enabled": False})
    m0 = plant.momentum()
    for _ in range(40_000):
        plant.step(np.zeros(4))
    drift = _relative_drift(m0, plant.momentum())
    assert max(drift.values()) <= 1e-9, drift
    assert plant.t == 40.0


def test_momentum_is_conserved_over_40s_with_constant_joint_torques(default_params):
    # Joint torques are internal: they move the arm (and turn the base) but change no momentum.
    plant = _plant(default_params, **{"disturbance.enabled": False})
    m0 = plant.momentum()
    tau = np.array([0.4, -0.3, 0.2, -0.1])
    for _ in range(40_000):
        plant.step(tau)
    assert np.abs(plant.state.v[3:]).max() > 0.5  # the arm really moved
    drift = _relative_drift(m0, plant.momentum())
    assert max(drift.values()) <= 1e-9, drift


def test_capture_event_conserves_total_momentum(default_params):
    params = default_params.with_overrides({
        "plant": {"payload.mode": "capture", "payload.capture_time": 0.5,
                  "payload.velocity": [0.3, -0.6], "payload.spin": 0.25,
                  "disturbance.enabled": False}})
    plant = Plant(params.node("plant"))
    before = None
    for _ in range(1000):
        if plant.state.step == plant.capture_step:
            before = plant.momentum_with_free_payload()
        plant.step(np.zeros(4))
    assert plant.state.captured and before is not None
    after = plant.robot_momentum()
    drift = _relative_drift(before, after)
    assert max(drift.values()) <= 1e-9, drift
    # The free payload's momentum was merged: it is not the arm's alone.
    arm = plant.arm_only.momentum(plant.state.q, plant.state.v)
    assert np.linalg.norm(after.linear - arm.linear) > 1.0


def test_robot_momentum_is_conserved_before_capture(default_params):
    params = default_params.with_overrides({
        "plant": {"payload.mode": "capture", "payload.capture_time": 1.0,
                  "disturbance.enabled": False}})
    plant = Plant(params.node("plant"))
    m0 = plant.robot_momentum()
    for _ in range(900):
        plant.step(np.zeros(4))
    assert not plant.state.captured
    drift = _relative_drift(m0, plant.robot_momentum())
    assert max(drift.values()) <= 1e-9, drift


def test_disturbance_is_reproducible_from_its_seed_and_absent_when_off():
    theta_dot = np.array([0.2, -0.1, 0.0, 0.3])
    a = JointDisturbance(4, True, 0.8, 5.0, 10.0, 2.0, seed=11)
    b = JointDisturbance(4, True, 0.8, 5.0, 10.0, 2.0, seed=11)
    c = JointDisturbance(4, True, 0.8, 5.0, 10.0, 2.0, seed=12)
    seq_a = np.array([a(k * 1e-3, theta_dot) for k in range(100)])
    seq_b = np.array([b(k * 1e-3, theta_dot) for k in range(100)])
    seq_c = np.array([c(k * 1e-3, theta_dot) for k in range(100)])
    assert np.array_equal(seq_a, seq_b)
    assert np.abs(seq_a - seq_c).max() > 0.1
    # d_i = 0.8 sign(thdot) + 5 sin(10 t) + 2 rand(0,1): the random part is within [0, 2).
    deterministic = 0.8 * np.sign(theta_dot) + 5 * np.sin(10 * np.arange(100)[:, None] * 1e-3)
    rand_part = seq_a - deterministic
    assert rand_part.min() >= 0.0 and rand_part.max() < 2.0 and rand_part.std() > 0.3
    off = JointDisturbance(4, False, 0.8, 5.0, 10.0, 2.0, seed=11)
    assert not np.any([off(k * 1e-3, theta_dot) for k in range(10)])


def test_disturbed_runs_are_identical_for_the_same_seed(default_params):
    runs = []
    for _ in range(2):
        plant = _plant(default_params)
        for _ in range(300):
            plant.step(np.zeros(4))
        runs.append(plant.state.v.copy())
    assert np.array_equal(runs[0], runs[1])
    other = _plant(default_params, **{"disturbance.seed": 99})
    for _ in range(300):
        other.step(np.zeros(4))
    assert np.abs(other.state.v - runs[0]).max() > 1e-6


def test_sensor_noise_is_seeded_and_off_by_default(default_params):
    clean = _plant(default_params).measure()
    assert np.array_equal(clean.theta, np.array(default_params.shared["initial.theta"]))
    noisy = [_plant(default_params, **{"noise.enabled": True, "noise.position_std": 1e-3,
                                       "noise.velocity_std": 1e-3}).measure() for _ in range(2)]
    assert np.array_equal(noisy[0].theta, noisy[1].theta)
    assert 0 < np.abs(noisy[0].theta - clean.theta).max() < 1e-2


def test_rk4_substeps_converge(default_params):
    finals = {}
    for sub in (1, 4):
        plant = _plant(default_params, **{"disturbance.enabled": False,
                                          "integrator.substeps": sub})
        for _ in range(2000):
            plant.step(np.array([2.0, -1.0, 1.0, -2.0]))
        finals[sub] = plant.state.q.copy()
    # Fourth order: 1 ms steps already agree with 0.25 ms substeps to well below a microradian.
    assert np.abs(finals[1] - finals[4]).max() < 1e-7


def test_compiled_rk4_is_the_numpy_rk4_bit_for_bit(default_params):
    """rk4's stage and sum kernels do numpy's operations in numpy's order (rk4_kernels)."""
    import pinocchio as pin

    from spacebot_ros.dynamics.plant import rk4

    plant = _plant(default_params, **{"disturbance.enabled": False})
    for _ in range(50):
        plant.step(np.array([20.0, -10.0, 5.0, -8.0]))
    model, q, v = plant.model, plant.state.q.copy(), plant.state.v.copy()
    tau = np.r_[0.0, 0.0, 0.0, 20.0, -10.0, 5.0, -8.0]
    for substeps in (1, 3):
        h = 1e-3 / substeps
        qn, vn = q.copy(), v.copy()
        for _ in range(substeps):  # the classic RK4, as numpy lines
            f = lambda q_, v_: pin.aba(model.model, model.data, q_, v_, tau).copy()  # noqa: E731
            a1 = f(qn, vn)
            v2 = vn + 0.5 * h * a1
            a2 = f(qn + 0.5 * h * vn, v2)
            v3 = vn + 0.5 * h * a2
            a3 = f(qn + 0.5 * h * v2, v3)
            v4 = vn + h * a3
            a4 = f(qn + h * v3, v4)
            qn = qn + h / 6.0 * (vn + 2.0 * (v2 + v3) + v4)
            vn = vn + h / 6.0 * ((a4 + 2.0 * (a2 + a3)) + a1)
        qk, vk = rk4(model, q, v, tau, 1e-3, substeps)
        assert np.array_equal(qk, qn) and np.array_equal(vk, vn)
        assert not np.array_equal(qk, q)  # it moved
