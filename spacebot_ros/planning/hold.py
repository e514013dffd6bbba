"""Baseline planner: hold the initial joint angles (the 'arm held still' case).

The reference case the reactionless planners are compared against (Tables 5-6); with the PD
law of ``control.pd`` it is the default scenario.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from spacebot_ros.dynamics.plant import Measurement
from spacebot_ros.interfaces import Reference


class HoldPlanner:
    """q_d = theta(0), qdot_d = qddot_d = 0: the 'arm held still' case."""

    def __init__(self, params: Mapping[str, Any]) -> None:
        self.q_d = np.asarray(params["initial.theta"], float)
        self.zero = np.zeros_like(self.q_d)

    def step(self, meas: Measurement) -> Reference:
        return Reference(meas.t, self.q_d.copy(), self.zero.copy(), self.zero.copy())
