"""ARNS planner (Eq. 19 feedback form): explicit state, diagnostics, and the closed-loop orderings.

The ordering tests run seven 40 s scenarios (in a process pool of two, through the comparison
command's own runner) and assert what issue 3 asks, each on mean |omega0| and RMS omega0 over the
scenario's metrics window (paper: 5-40 s; capture: 10-40 s, i.e. after the capture).
"""

from pathlib import Path

import numpy as np
import pytest

from spacebot_ros import msg_schemas
from spacebot_ros.bag import encode
from spacebot_ros.compare import plan_compare as pc
from spacebot_ros.compare import plan_recording
from spacebot_ros.control.tracking import ComputedTorqueController
from spacebot_ros.dynamics.plant import Plant
from spacebot_ros.factory import make_planner
from spacebot_ros.params import ConfigError, load_params
from spacebot_ros.planning.arns import ArnsPlanner

ROOT = Path(__file__).resolve().parents[1]
DEFAULT = ROOT / "config" / "default.yaml"
CAPTURE = ROOT / "config" / "scenario_capture.yaml"


def _params(files=(DEFAULT,), **planner):
    return load_params(
        list(files),
        {"planner": {"kind": "arns", **planner}, "controller": {"torque_limit": [1000.0] * 4}},
    )


def _measurements(params, steps):
    """Measurements of a closed loop (ARNS nominal + computed torque), to replay to planners."""
    plant = Plant(params.node("plant"))
    planner = make_planner(
        params.with_overrides({"planner": {"reading": "nominal"}}).node("planner")
    )
    ctl = ComputedTorqueController(params.node("controller"))
    meas, out = plant.measure(), []
    for _ in range(steps):
        out.append(meas)
        meas = plant.step(ctl.step(meas, planner.step(meas)).tau)
    return out


@pytest.mark.parametrize(
    "reading,kind",
    [("theta", "sw_rls"), ("theta", "forgetting"), ("payload", "sw_rls"), ("payload", "rls")],
)
def test_arns_state_round_trip_gives_identical_references(reading, kind):
    params = _params(reading=reading, **{"identifier.kind": kind, "identifier.window": 40})
    meas = _measurements(params, 200)
    a = ArnsPlanner(params.node("planner"))
    for m in meas[:120]:
        a.step(m)
    b = ArnsPlanner(params.node("planner"))
    b.load_state(a.state())
    for m in meas[120:]:
        ra, rb = a.step(m), b.step(m)
        assert np.array_equal(ra.q_d, rb.q_d) and np.array_equal(ra.qd_d, rb.qd_d)
        assert np.array_equal(ra.qdd_d, rb.qdd_d)


@pytest.mark.parametrize("reading", ["nominal", "theta", "payload"])
def test_diagnostics_serialize_as_identifier_state_and_fast_encoder_matches_rosbags(reading):
    params = _params(reading=reading)
    planner = ArnsPlanner(params.node("planner"))
    for m in _measurements(params, 30):
        planner.step(m)
    diag = planner.diagnostics()
    n_theta = {"nominal": 5, "theta": 5, "payload": 7}[reading]
    assert diag["theta_hat"].shape == (n_theta, 1) == (diag["rows"], diag["cols"])
    assert np.all(np.isfinite(diag["theta_hat"]))
    if IDENT not in encode.TYPESTORE.types:
        msg_schemas.register_types(encode.TYPESTORE)
    msg = encode.TYPESTORE.types[IDENT](
        header=encode.header(123_456_789),
        kind=diag["kind"],
        reading=diag["reading"],
        theta_hat=np.ravel(diag["theta_hat"]),
        rows=diag["rows"],
        cols=diag["cols"],
        eps1=np.asarray(diag["eps1"]),
        eps2=np.asarray(diag["eps2"]),
        trace_pn=float(diag["trace_pn"]),
        n_samples=int(diag["n_samples"]),
    )
    want = encode.TYPESTORE.serialize_cdr(msg, IDENT)
    encoder = plan_recording.IdentifierStateEncoder(*plan_recording.layout_key(diag))
    fast = encoder(123_456_789, diag)
    assert fast == want


IDENT = plan_recording.IDENTIFIER_TYPE


def test_planner_section_refuses_an_unknown_reading():
    with pytest.raises(ConfigError) as exc:
        load_params([DEFAULT], {"planner": {"kind": "arns", "reading": "bogus"}})
    assert "planner.reading" in str(exc.value) and "'payload'" in str(exc.value)


def test_factory_builds_every_planner_kind(default_params):
    for kind in ("hold", "rns_open_loop", "arns"):
        node = default_params.with_overrides({"planner": {"kind": kind}}).node("planner")
        ref = make_planner(node).step(Plant(default_params.node("plant")).measure())
        assert ref.q_d.shape == (4,) and np.all(np.isfinite(ref.qd_d))


# --------------------------------------------------------------------------- closed loop
RUNS = {  # (scenario, case) -> files
    ("paper", "rns_nominal"): (DEFAULT,),
    ("paper", "eq19_nominal"): (DEFAULT,),
    ("paper", "theta_rls"): (DEFAULT,),
    ("paper", "theta_sw_rls"): (DEFAULT,),
    ("capture", "payload_rls"): (DEFAULT, CAPTURE),
    ("capture", "payload_forgetting"): (DEFAULT, CAPTURE),
    ("capture", "payload_sw_rls"): (DEFAULT, CAPTURE),
}


@pytest.fixture(scope="module")
def closed_loop():
    """The seven 40 s runs, defaults of the planner section, the comparison's controller."""
    jobs = []
    for (scenario, name), files in RUNS.items():
        case = pc.CASE_BY_NAME[name]
        params = load_params(list(files)).with_overrides(
            pc.case_overrides(scenario, case, {}, pc.DEFAULT_TORQUE_LIMIT, 4)
        )
        jobs.append(
            {
                "params": params,
                "scenario": scenario,
                "case": name,
                "label": case.label,
                "oracle": case.oracle,
                "bag_root": None,
                "kp": pc.CT_KP,
                "kd": pc.CT_KD,
                "diag_every": 0,
            }
        )
    rows = pc.run_all(jobs, 2, quiet=True)
    table = {(r["scenario"], r["case"]): r for r in rows}
    print("\n" + pc.format_table(rows, ["paper", "capture"]))
    return table


def _both(row):
    return row["omega0_mean_abs_deg_s"], row["omega0_rms_deg_s"]


def test_sw_rls_beats_rls_in_the_theta_reading(closed_loop):
    sw, rls = (
        _both(closed_loop[("paper", "theta_sw_rls")]),
        _both(closed_loop[("paper", "theta_rls")]),
    )
    assert sw[0] < rls[0] and sw[1] < rls[1], (sw, rls)


def test_sw_rls_theta_reading_beats_open_loop_nominal_rns(closed_loop):
    sw = _both(closed_loop[("paper", "theta_sw_rls")])
    rns = _both(closed_loop[("paper", "rns_nominal")])
    assert sw[0] < rns[0] and sw[1] < rns[1], (sw, rns)


def test_after_a_capture_windowed_and_forgetting_beat_rls_in_the_payload_reading(closed_loop):
    rls = _both(closed_loop[("capture", "payload_rls")])
    for name in ("payload_sw_rls", "payload_forgetting"):
        other = _both(closed_loop[("capture", name)])
        assert other[0] < rls[0] and other[1] < rls[1], (name, other, rls)


def test_best_configuration_meets_the_goal_of_0_05_deg_s(closed_loop):
    """Eq. (19) on the nominal model (the best measured, docs/method.md §3)."""
    assert closed_loop[("paper", "eq19_nominal")]["omega0_mean_abs_deg_s"] <= 0.05


def test_plan_compare_writes_a_bag_per_case_with_identifier_state_and_a_json_table(tmp_path):
    import json

    from rosbags.highlevel import AnyReader

    argv = [
        "-p",
        str(DEFAULT),
        "--scenario",
        "paper",
        "--cases",
        "hold,theta_sw_rls",
        "--duration",
        "0.2",
        "--bag-root",
        str(tmp_path),
        "--jobs",
        "1",
        "-q",
    ]
    assert pc.main(argv) == 0
    table = json.loads((tmp_path / "plan_compare.json").read_text())
    assert [r["case"] for r in table["rows"]] == ["hold", "theta_sw_rls"]
    bag = Path(table["rows"][1]["bag"])
    with AnyReader([bag]) as reader:
        counts = {c.topic: c.msgcount for c in reader.connections}
        conn = [c for c in reader.connections if c.topic == plan_recording.IDENTIFIER_TOPIC]
        last = None
        for c, _, raw in reader.messages(connections=conn):
            last = reader.deserialize(raw, c.msgtype)
    assert counts[plan_recording.IDENTIFIER_TOPIC] == counts["/spacebot/reference"] == 200
    assert last.reading == "theta" and last.kind == "sw_rls" and last.n_samples == 200
    assert len(last.theta_hat) == last.rows == 5


def test_the_compiled_change_detector_is_the_low_pass_and_threshold_it_states():
    """``capture_detected`` (one compiled call): residual <- residual + 0.2 (eps1 - residual)
    on the first rows, then max |residual| > threshold, off at threshold 0."""
    from spacebot_ros.planning.arns import RESIDUAL_ALPHA, capture_detected

    rng = np.random.default_rng(2)
    got, want = np.zeros(2), np.zeros(2)
    for k in range(200):
        eps1 = rng.normal(0.0, 1.0 if k < 150 else 5.0, 3)
        threshold = 0.0 if k % 7 == 0 else 2.0
        want += RESIDUAL_ALPHA * (eps1[:2] - want)
        fired = capture_detected(got, eps1, threshold)
        np.testing.assert_array_equal(got, want)
        assert fired == (threshold > 0.0 and np.abs(want).max() > threshold)
