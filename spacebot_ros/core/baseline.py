"""Baseline planner and controller: hold the initial joint angles with a PD law.

They are the stand-ins the foundation runs until the reactionless planner and the adaptive
controllers are selected, and the S0 baseline the paper's schemes are compared against.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from spacebot_ros.core.interfaces import ControlOutput, Reference, saturate
from spacebot_ros.core.plant import Measurement


class HoldPlanner:
    """q_d = theta(0), qdot_d = qddot_d = 0: the 'arm held still' case."""

    def __init__(self, params: Mapping[str, Any]) -> None:
        self.q_d = np.asarray(params["initial.theta"], float)
        self.zero = np.zeros_like(self.q_d)

    def step(self, meas: Measurement) -> Reference:
        return Reference(meas.t, self.q_d.copy(), self.zero.copy(), self.zero.copy())


class PdController:
    """tau = -kp (theta - q_d) - kd (thetadot - qdot_d), saturated at the torque limit."""

    def __init__(self, params: Mapping[str, Any]) -> None:
        self.kp = np.asarray(params["pd.kp"], float)
        self.kd = np.asarray(params["pd.kd"], float)
        self.limit = np.asarray(params["torque_limit"], float)

    def step(self, meas: Measurement, ref: Reference) -> ControlOutput:
        e = meas.theta - ref.q_d
        ed = meas.theta_dot - ref.qd_d
        tau, sat = saturate(-self.kp * e - self.kd * ed, self.limit)
        return ControlOutput(tau, sat, {"e": e})
