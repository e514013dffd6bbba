"""Baseline controller: a PD law on the joint errors, saturated at the torque limit.

The S0 baseline the paper's schemes (S1-S4) are compared against (Tables 3-4).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from spacebot_ros.dynamics.plant import Measurement
from spacebot_ros.interfaces import ControlOutput, Reference, saturate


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
