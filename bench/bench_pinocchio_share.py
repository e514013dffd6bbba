"""Pinocchio's own share of the proposed pipeline's step (ARNS payload planner + S5, 1 kHz).

Times, alone and at the state a 3 s S5 run ends in, each Pinocchio call the step makes: the
planner's kinematics pass (``computeCentroidalMap``, ``computeJointJacobian``), S5's model
(``crba`` twice: the identified and the nominal model, ``nonLinearEffects``) and the plant's
RK4 (``aba`` four times); then the loop's parts alone at that state. The rest of
``bench_step_cost.py``'s total is Python around the calls and the compiled kernels
(docs/method.md §5.7). Prints µs per call and per step; asserts nothing.

    .venv/bin/python bench/bench_pinocchio_share.py [--calls 20000]
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pinocchio as pin

from spacebot_ros.interfaces import Reference
from spacebot_ros.params import load_params
from spacebot_ros.sim.simulator import Simulator

CFG = Path(__file__).resolve().parents[1] / "config"


def per_call(f: Callable[[], object], calls: int) -> float:
    """Best-of-3 µs per call of ``f``."""
    f()
    best = float("inf")
    for _ in range(3):
        t0 = time.perf_counter()
        for _ in range(calls):
            f()
        best = min(best, (time.perf_counter() - t0) / calls * 1e6)
    return best


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--calls", type=int, default=20000)
    args = ap.parse_args()
    params = load_params([CFG / "default.yaml", CFG / "planner_arns_payload.yaml",
                          CFG / "schemes" / "s5_model_pso_elm_1khz.yaml"],
                         {"/**": {"run.duration": 3.0}})
    sim = Simulator(params)
    sim.run(bag_root=None)
    mmap, dyn, plant = sim.planner.mmap, sim.controller.dyn, sim.plant.model
    q, v = sim.plant.state.q.copy(), sim.plant.state.v.copy()
    tau = np.zeros(q.size)
    n = args.calls
    us = {
        "computeCentroidalMap": per_call(lambda: pin.computeCentroidalMap(mmap.model, mmap.data,
                                                                          q), n),
        "computeJointJacobian": per_call(lambda: pin.computeJointJacobian(
            mmap.model, mmap.data, q, mmap._jid), n),
        "crba": per_call(lambda: pin.crba(dyn.model, dyn.data, q), n),
        "nonLinearEffects": per_call(lambda: pin.nonLinearEffects(dyn.model, dyn.data, q, v), n),
        "aba": per_call(lambda: pin.aba(plant.model, plant.data, q, v, tau), n),
    }
    for name, t in us.items():
        print(f"{name:22} {t:6.1f} us")
    planner = us["computeCentroidalMap"] + us["computeJointJacobian"]
    controller = 2 * us["crba"] + us["nonLinearEffects"]
    rk4 = 4 * us["aba"]
    print(f"per S5 step: planner {planner:.1f} + controller {controller:.1f} + plant {rk4:.1f} "
          f"= {planner + controller + rk4:.1f} us")
    # the loop's parts alone at that state (the same measurement each call: the planner's
    # kinematics cache hits, so its step is a lower bound)
    ctrl, meas = sim.controller, sim.plant.measure()
    ref = Reference(meas.t, meas.theta + 1e-5, meas.theta_dot.copy(), np.zeros(meas.theta.size))
    m_star, c_star = ctrl.joint_dynamics(meas)
    q_model = ctrl._state(meas)[0]
    law = ctrl.law
    ev = law.evaluate(law.beta, meas.theta, meas.theta_dot, ref.q_d, ref.qd_d, ref.qdd_d,
                      ctrl.ones)
    parts = {
        "controller step": lambda: ctrl.step(meas, ref),
        "  M*, c* (crba, nle, kernel)": lambda: ctrl.joint_dynamics(meas),
        "  the law (kernel)": lambda: law.evaluate(law.beta, meas.theta, meas.theta_dot,
                                                   ref.q_d, ref.qd_d, ref.qdd_d, ctrl.ones),
        "  robust bound (crba, kernel)": lambda: ctrl._robust_scale(q_model, m_star),
        "  torque and saturation": lambda: ctrl._torque(ev.tau, m_star, c_star),
        "planner step": lambda: sim.planner.step(meas),
        "plant step": lambda: sim.plant.step(np.zeros(meas.theta.size)),
    }
    for name, f in parts.items():
        print(f"{name:30} {per_call(f, n // 4):6.1f} us")


if __name__ == "__main__":
    main()
