"""The paper's Theta reading (Eq. 17): omega0 = [1, -thetadot] . [c; a], identified per step.

ARNS (planning.arns) takes a-hat from Theta-hat = [c; a] when ``reading`` is ``theta``; the
identifier behind it is one of the RLS family of ``identification.rls`` (Eq. 18a/b).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from spacebot_ros.identification.rls import Identifier, identifier_for_rows


def identifier_options(params: Mapping[str, Any]) -> dict[str, Any]:
    """Window (steps), forgetting factor (per step), delta and PN clamp from the parameters."""
    pn_max = float(params["identifier.pn_max"])
    return {
        "window": int(params["identifier.window"]),
        "lam": float(params["identifier.lambda"]),
        "delta": float(params["identifier.delta"]),
        "pn_max": pn_max if pn_max > 0 else None,
    }


class ThetaIdentifier:
    """The paper's reading: identify Theta = [c; a] from omega0 = c - a^T thetadot (Eq. 17).

    One regressor row per control step, Psi = [1, -thetadot], Phi = omega0. Theta varies with
    theta (a = H_omega_phi^T / H_omega), which is what the window of SW-RLS is meant to track.
    """

    def __init__(self, kind: str, n_joints: int, theta0: np.ndarray, **opts: Any) -> None:
        self.kind = kind
        self.ident: Identifier = identifier_for_rows(kind, n_joints + 1, 1, theta0=theta0, **opts)

    def update(self, theta_dot: np.ndarray, omega0: float) -> np.ndarray:
        """Absorb one sample; return Theta-hat = [c, a_1..a_n]."""
        psi = np.empty(len(theta_dot) + 1)
        psi[0] = 1.0
        np.negative(theta_dot, out=psi[1:])
        return self.ident.update(psi, (omega0,))[:, 0]

    @property
    def estimate(self) -> np.ndarray:
        return self.ident.estimate[:, 0]
