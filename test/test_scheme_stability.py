"""Every scheme preset S0-S4 keeps the full plant stable for 40 s on the paper scenario.

Ten runs (five schemes x the paper and 1 kHz settings), the paper scenario of
``spacebot compare`` (config/default.yaml + the planner files, payload attached, joint
disturbance on), in a pool of two processes, shared through one module-scope fixture. Stable
means: the state stays finite; after the start transient (q_dot_d(0) != theta_dot(0), ~0.1 s)
no torque reaches the 500 N m limit, i.e. all saturated joint-steps fall in that transient;
the tracking error and the spacecraft rate stay bounded over the paper's 5-40 s window. The
bounds are loose on purpose (a diverging run breaks them by 10x: unstable K saturates 30-40 %
of the joint-steps and reaches errors of 10-100 deg); the tight numbers are in
docs/method.md §4.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from spacebot_ros.compare.compare_schemes import (
    SCHEMES,
    SETTINGS,
    make_jobs,
    paper_scenario,
    run_jobs,
)

TRANSIENT_STEPS = 4 * 150  # joint-steps of the first 0.15 s: the only ones allowed to saturate


@pytest.fixture(scope="module")
def runs() -> dict[tuple[str, str], dict[str, Any]]:
    jobs = make_jobs(paper_scenario(), SCHEMES, SETTINGS, bag_root=None)
    results = run_jobs(jobs, processes=2)
    return {(r["setting"], r["scheme"]): r for r in results}


@pytest.mark.parametrize("setting", SETTINGS)
@pytest.mark.parametrize("scheme", SCHEMES)
def test_scheme_keeps_plant_stable_for_40_s(runs: dict, scheme: str, setting: str) -> None:
    r = runs[(setting, scheme)]
    assert r["sim_time_s"] == pytest.approx(40.0)
    assert r["finite"]
    assert r["saturated_joint_steps"] <= TRANSIENT_STEPS  # measured 39-54
    rms, emax = np.asarray(r["error_rms_deg"]), np.asarray(r["error_max_deg"])
    assert np.all(rms < 8.0), rms  # measured: S0, S1 <= 6.2 (joint 4), S2-S4 <= 2.3 deg
    assert np.all(emax < 30.0), emax  # measured: S0, S1 <= 20.6, S2-S4 <= 15.6 deg
    assert abs(r["omega_mean_deg_s"]) < 1.0 and r["omega_rms_deg_s"] < 3.0  # measured <= 1.35


def test_adaptive_schemes_track_better_than_pd_alone(runs: dict) -> None:
    """The adaptive term earns its keep: S2-S4 beat S0 on every joint's RMS, in both settings
    (measured: by 1.7-2.8x on joints 2-4)."""
    for setting in SETTINGS:
        pd = np.asarray(runs[(setting, "s0_pd")]["error_rms_deg"])
        for scheme in ("s2_elm", "s3_robust_elm", "s4_pso_elm"):
            rms = np.asarray(runs[(setting, scheme)]["error_rms_deg"])
            assert np.all(rms < pd), (setting, scheme, rms, pd)
