"""The K study (docs/method.md §4.4): where K = 500 is stable and why, on the paper scenario.

Each case runs 2 s of the paper scenario (config/default.yaml + the planner files, disturbance
on) with Scheme 3's paper preset, K / M_ii / coupling / substeps overridden. The fast mode of
r = ed + Lambda e under tau = M_ii (... - K r) is rdot = -K P r with P = M_true^-1 diag(M_ii)
(joint block of the true inverse inertia, payload included), so with lambda = max eig P along
the run:

* 1 kHz zero-order hold: r_{k+1} = (1 - K lambda dt) r_k, stable iff K lambda dt < 2;
* continuous coupling, RK4 with substep h = dt / substeps: stable iff K lambda h < 2.785.

"Unstable" (measurable): over 1-2 s more than 10 % of the joint-steps saturate the 500 N m
limit, or some joint's RMS error exceeds 2 deg, or the state is not finite. "Stable": no
joint-step saturates over 1-2 s (only the start transient does: q_dot_d(0) != theta_dot(0))
and every joint's RMS error over 1-2 s is below 1.5 deg (measured <= 0.84). lambda is measured
along each run from the plant's true model (the test may look at the truth; the controller never
does).

What holds (measured, docs/method.md §4): with the diagonal M_ii (lambda ~ 20 here)
K = 500 diverges at 1 kHz within milliseconds and in RK4 with one substep, and is stable with
6 substeps; with the effective M_ii (lambda ~ 2.4) K = 500 is stable even at 1 kHz, K = 1000
is not. So "K = 500 needs the continuous coupling" is true for the diagonal M_ii only.
"""

from __future__ import annotations

from concurrent.futures import ProcessPoolExecutor
from typing import Any

import numpy as np
import pytest

from spacebot_ros.compare.compare_schemes import merge, paper_scenario, preset_file
from spacebot_ros.control.adaptive import axis_inertias
from spacebot_ros.dynamics.model import N_BASE
from spacebot_ros.params import load_params

DURATION = 2.0
DT = 1e-3
RK4_LIMIT = 2.785  # real-axis stability bound of classic RK4
ZOH_LIMIT = 2.0


def _case(coupling: str, mii: str, K: float, substeps: int) -> dict[str, dict[str, Any]]:
    return {
        "/**": {"run.coupling": coupling},
        "plant": {"integrator.substeps": substeps},
        "controller": {"mii": mii, "gains.K": [K] * 4},
    }


CASES: dict[str, tuple[str, dict[str, dict[str, Any]]]] = {
    "zoh_diagonal_500": ("paper", _case("zoh", "diagonal", 500.0, 1)),
    "rk4x1_diagonal_500": ("paper", _case("continuous", "diagonal", 500.0, 1)),
    "rk4x6_diagonal_500": ("paper", _case("continuous", "diagonal", 500.0, 6)),
    "zoh_effective_500": ("paper", _case("zoh", "effective", 500.0, 1)),
    "zoh_effective_1000": ("paper", _case("zoh", "effective", 1000.0, 1)),
    "preset_1khz": ("1khz", {}),
    "preset_paper": ("paper", {}),
}


def run_case(name: str) -> dict[str, Any]:
    """Run one case; return its metrics and lambda_max (effective and diagonal M_ii)."""
    from spacebot_ros.sim.simulator import Simulator

    setting, over = CASES[name]
    sc = paper_scenario()
    files = [*sc.files, preset_file("s3_robust_elm", setting)]
    window = {"/**": {"run.duration": DURATION, "run.metrics_window": [1.0, DURATION]}}
    params = load_params(files, merge(sc.overrides, over, window))
    sim = Simulator(params)
    thetas: list[np.ndarray] = []
    late = [0, 0]  # saturated joint-steps and joint-steps over 1-2 s
    ctrl = sim.controller
    hook = "end_step" if sim.continuous else "step"
    inner = getattr(ctrl, hook)

    def logged(a, b):  # noqa: ANN001, ANN202
        m = a.meas if sim.continuous else a
        if m.step % 20 == 0:
            thetas.append(np.array(m.theta))
        out = inner(a, b)
        if m.t >= 1.0:
            late[0] += int(np.count_nonzero(out.saturated))
            late[1] += len(out.saturated)
        return out

    setattr(ctrl, hook, logged)
    res = sim.run(None)
    true, nominal = sim.plant.with_payload, ctrl.nominal
    lam = {"effective": 0.0, "diagonal": 0.0}
    for th in thetas:
        if not np.all(np.isfinite(th)):
            break
        q = np.r_[0.0, 0.0, 0.0, th]
        minv = np.linalg.inv(true.mass_matrix(q))[N_BASE:, N_BASE:]
        for mode in lam:
            m_ii = axis_inertias(nominal, q, mode)
            lam[mode] = max(lam[mode], float(np.max(np.linalg.eigvals(minv * m_ii).real)))
    err = res.metrics["tracking_error_deg"]
    return {
        "rms": np.asarray(err["rms"]),
        "sat": late[0] / max(late[1], 1),
        "finite": bool(np.all(np.isfinite(res.final_q))),
        "lam": lam,
        "K": float(params.get("controller", "gains.K")[0]),
        "mii": params.get("controller", "mii"),
        "substeps": int(params.get("plant", "integrator.substeps")),
    }


@pytest.fixture(scope="module")
def study() -> dict[str, dict[str, Any]]:
    names = list(CASES)
    with ProcessPoolExecutor(max_workers=2) as pool:
        return dict(zip(names, pool.map(run_case, names), strict=True))


def unstable(r: dict[str, Any]) -> bool:
    return (
        (not r["finite"])
        or r["sat"] > 0.10
        or bool(np.nanmax(r["rms"]) > 2.0)
        or bool(np.any(np.isnan(r["rms"])))
    )


def stable(r: dict[str, Any]) -> bool:
    return r["finite"] and r["sat"] == 0.0 and bool(np.max(r["rms"]) < 1.5)


def loop_number(r: dict[str, Any]) -> float:
    """K lambda_max h: the quantity the stability bounds are on (h = dt / substeps)."""
    return r["K"] * r["lam"][r["mii"]] * DT / r["substeps"]


def test_paper_gain_diverges_at_1khz_with_the_diagonal_mii(study: dict) -> None:
    r = study["zoh_diagonal_500"]
    assert loop_number(r) > 3 * ZOH_LIMIT  # measured K lambda dt ~ 10 (lambda ~ 20)
    assert unstable(r), r


def test_continuous_coupling_needs_substeps_then_is_stable_at_paper_gain(study: dict) -> None:
    one, six = study["rk4x1_diagonal_500"], study["rk4x6_diagonal_500"]
    assert loop_number(one) > RK4_LIMIT and unstable(one), one
    assert loop_number(six) < 0.8 * RK4_LIMIT and stable(six), six  # measured ~1.8


def test_effective_mii_keeps_paper_gain_stable_at_1khz_but_not_twice_it(study: dict) -> None:
    k500, k1000 = study["zoh_effective_500"], study["zoh_effective_1000"]
    # lambda with the effective M_ii is ~8x smaller than with the diagonal one on the same run
    assert k500["lam"]["effective"] < k500["lam"]["diagonal"] / 5
    assert loop_number(k500) < 0.7 * ZOH_LIMIT and stable(k500), k500  # measured ~1.2
    assert loop_number(k1000) > ZOH_LIMIT and unstable(k1000), k1000


def test_both_presets_are_stable_with_margin(study: dict) -> None:
    khz, paper = study["preset_1khz"], study["preset_paper"]
    assert khz["K"] == 400.0 and paper["K"] == 500.0
    assert stable(khz) and stable(paper), (khz, paper)
    # 1 kHz preset: the PD loop number stays well inside the zoh bound (the adaptive network's
    # extra loop gain is what sets the measured limit, K 550-600 over 40 s, hence K = 400)
    assert loop_number(khz) < 0.5 * ZOH_LIMIT
    assert loop_number(paper) < 0.25 * RK4_LIMIT  # 2 substeps: a factor 4 margin
