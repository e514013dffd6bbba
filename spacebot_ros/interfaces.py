"""The two seams of the loop: a planner turns a measurement into a joint reference, a controller
turns a measurement and a reference into joint torques.

The in-process simulator and the ROS nodes call exactly these methods, once per control step, so
a user-defined planner or controller plugs into both by implementing them (README shows how).
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Protocol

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


class LazyTerms(Mapping[str, np.ndarray]):
    """A ``ControlOutput.terms`` computed on first access: the in-process loop records no
    controller terms, so it need not pay for them (~10 µs a step for S5's). ``make`` must
    capture what it reads by value (copies of state that changes in place)."""

    __slots__ = ("_make", "_terms")

    def __init__(self, make: Callable[[], dict[str, np.ndarray]]) -> None:
        self._make: Callable[[], dict[str, np.ndarray]] | None = make
        self._terms: dict[str, np.ndarray] = {}

    def _get(self) -> dict[str, np.ndarray]:
        if self._make is not None:
            self._terms, self._make = self._make(), None
        return self._terms

    def __getitem__(self, key: str) -> np.ndarray:
        return self._get()[key]

    def __iter__(self) -> Iterator[str]:
        return iter(self._get())

    def __len__(self) -> int:
        return len(self._get())


@dataclass
class ControlOutput:
    """Joint torques to apply, and what the controller wants recorded about them."""

    tau: np.ndarray
    saturated: np.ndarray  # bool per joint
    terms: Mapping[str, np.ndarray] = field(default_factory=dict)  # e.g. tau_pd, tau_a, tau_r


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
    # (the node after publishing it), through :func:`after_step` (or the hook
    # :func:`after_step_hook` resolves once, for a loop that calls it at 1 kHz).


def after_step_hook(controller: object) -> Callable[[], None] | None:
    """A controller's optional ``after_step`` hook, bound, or None if it has none."""
    return getattr(controller, "after_step", None)


def after_step(controller: object) -> None:
    """Run a controller's optional ``after_step`` hook (once per step, after its torque)."""
    hook = after_step_hook(controller)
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


def planner_view(params: Mapping[str, Any]) -> dict[str, Any]:
    """A planner's parameters (shared keys + its section): with ``run.planner_every`` = M it
    sees every M-th state, so its own step (its q_d integrator, filters) is M run.dt; its
    windows count its samples. The simulator and the planner node build it from this."""
    every = int(params.get("run.planner_every", 1))
    return dict(params) if every == 1 else {**params, "run.dt": every * float(params["run.dt"])}


def first_served(j: int, pipelined: bool) -> int:
    """The first step the planner's answer to state ``j`` serves: j, or with the planner one
    step ahead j + 1 (state 0's answer also serves step 0)."""
    return j + 1 if pipelined else j


def serving_answer(k: int, every: int, pipelined: bool) -> int:
    """Which state's answer serves step ``k`` when the planner runs on every ``every``-th
    state (``run.planner_every``): the newest one answered in time, M floor((k - p) / M)."""
    if pipelined:
        return 0 if k == 0 else every * ((k - 1) // every)
    return every * (k // every)


def first_step_serving(k: int, every: int, pipelined: bool) -> int:
    """The first step served by the answer that serves step ``k`` (``serving_answer``): the
    step whose reference the planner sent for it."""
    if pipelined and k == 0:
        return 0
    return first_served(serving_answer(k, every, pipelined), pipelined)


def served_reference(first: Reference, s: int, k: int, t: float, dt: float) -> Reference:
    """Step ``k``'s reference from the reference of step ``s`` <= k, the first one an answer
    serves: itself at k = s, else carried forward k - s steps (``lead_reference``). The node
    graph's controller and the simulator both go through here, so lockstep stays bit for bit."""
    return first if k == s else lead_reference(first, t, dt, k - s)


def saturate(tau: np.ndarray, limit: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Clip to +-limit; also return which joints were clipped (saturation is counted)."""
    clipped = np.clip(tau, -limit, limit)
    return clipped, clipped != tau
