"""The two seams of the loop: a planner turns a measurement into a joint reference, a controller
turns a measurement and a reference into joint torques.

The in-process simulator and the ROS nodes call exactly these methods, once per control step, so
a user-defined planner or controller plugs into both by implementing them (README shows how).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Protocol

import numpy as np

if TYPE_CHECKING:  # at run time the seams need no Pinocchio (a node's --help imports them)
    from spacebot_ros.dynamics.plant import Measurement


@dataclass
class Reference:
    """Desired joint motion for one step: q_d, qdot_d, qddot_d (rad, rad/s, rad/s^2)."""

    t: float
    q_d: np.ndarray
    qd_d: np.ndarray
    qdd_d: np.ndarray


@dataclass
class ControlOutput:
    """Joint torques to apply, and what the controller wants recorded about them."""

    tau: np.ndarray
    saturated: np.ndarray  # bool per joint
    terms: dict[str, np.ndarray] = field(default_factory=dict)  # e.g. tau_pd, tau_a, tau_r


class Planner(Protocol):
    def step(self, meas: Measurement) -> Reference:
        """Reference for the step starting at ``meas.t``."""
        ...


class Controller(Protocol):
    def step(self, meas: Measurement, ref: Reference) -> ControlOutput:
        """Torques to hold over the step starting at ``meas.t``."""
        ...

    # Optional: ``after_step(self) -> None``, work for the steps to come that this step's torque
    # does not need (S4's PSO scoring). Loops call it once per step after the torque is out
    # (the node after publishing it), through :func:`after_step`.


def after_step(controller: object) -> None:
    """Run a controller's optional ``after_step`` hook (once per step, after its torque)."""
    hook = getattr(controller, "after_step", None)
    if hook is not None:
        hook()


def lead_reference(ref: Reference, t: float, dt: float, steps: int = 1) -> Reference:
    """The reference of step k, planned from state k-1 (``run.pipeline_planner``).

    With the planner one step ahead, its answer to state k-1 serves step k: q_d advanced by
    dt qdot_d (what every planner's integrator q_d(k+1) = q_d(k) + dt qdot_d(k) gives),
    qdot_d and qddot_d held, stamped with step k's time ``t``. The torque path is then plant ->
    controller -> plant; the planner works while the controller answers. ``steps`` > 1: a
    realtime controller whose newest reference is older advances it that many steps.
    """
    lead = ref.q_d + dt * ref.qd_d if steps == 1 else ref.q_d + (steps * dt) * ref.qd_d
    return Reference(t, lead, ref.qd_d.copy(), ref.qdd_d.copy())


def saturate(tau: np.ndarray, limit: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Clip to +-limit; also return which joints were clipped (saturation is counted)."""
    clipped = np.clip(tau, -limit, limit)
    return clipped, clipped != tau
