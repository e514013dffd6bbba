"""Offline analysis through rosbags (issue 6): metrics, figures, metadata, errors, streaming."""

from __future__ import annotations

import csv
import gc
import json
import os
import subprocess
import sys
import tracemalloc
from pathlib import Path

import numpy as np
import pytest
from analysis_helpers import (
    Signals,
    run_info,
    sine_stats,
    write_bag,
    write_foreign_bag,
)

from spacebot_ros.analysis import cli, figures
from spacebot_ros.analysis.bagread import AnalysisError, read_run
from spacebot_ros.analysis.paper_values import SCHEMES, scheme_key
from spacebot_ros.analysis.series import KeptSeries
from spacebot_ros.analysis.tables import build_tables
from spacebot_ros.sim.simulator import Simulator

DT_NS = 1_000_000
STEPS = 3000
WINDOW = (0.5, 2.5)
K0, K1 = 500, 2500  # first and last step inside WINDOW
# e_j = C_j + A_j sin(W_j t + P_j) in degrees; omega0 = OC + OA sin(OW t + OP) in deg/s
C = np.array([0.3, -0.2, 0.5, 0.25])
A = np.array([0.1, 0.15, 0.05, 0.2])
W = 2 * np.pi * np.array([1.3, 1.7, 2.1, 2.5])
P = np.array([0.1, 0.7, -0.4, 2.0])
OC, OA, OW, OP = -0.2, 0.35, 2 * np.pi * 0.9, 0.3


def error_deg(t: np.ndarray) -> np.ndarray:
    return C + A * np.sin(np.outer(t, W) + P)


def omega_deg_s(t: np.ndarray) -> np.ndarray:
    return OC + OA * np.sin(OW * t + OP)


def known_signals(steps: int = STEPS) -> Signals:
    k = np.arange(steps)
    t = k * 1e-3
    q_d = np.column_stack([0.3 * np.sin(0.5 * t), 1.5 + 0.1 * t, -0.2 * t, np.cos(t)])
    qd_d = np.column_stack([0.15 * np.cos(0.5 * t), 0.1 + 0 * t, -0.2 + 0 * t, -np.sin(t)])
    return Signals(
        t_ns=k * DT_NS,
        theta=q_d + np.radians(error_deg(t)),
        q_d=q_d,
        qd_d=qd_d,
        omega0=np.radians(omega_deg_s(t)),
        alpha=0.4 * t,
        tau=np.column_stack([t, -t, 2 * t, 1 + t]),
        momentum=np.column_stack([10 + 0 * t, 4 + 0 * t, 3 + 1e-3 * t, 7 - t]),
        theta_hat=np.column_stack([np.tanh(t), 1 - np.exp(-t)]),
    )


@pytest.fixture(scope="module")
def known_bag(tmp_path_factory) -> Path:
    """3 s at 1 kHz; references logged 0.4 ms after their stamp and in reversed joint order."""
    root = tmp_path_factory.mktemp("known")
    return write_bag(
        root / "known-run",
        known_signals(),
        run_info("known", scheme="pso_elm", identifier="sw_rls"),
        js_delay_ns=150_000,
        ref_delay_ns=1_400_000,
        reversed_ref_names=True,
    )


def test_metrics_of_a_sinusoidal_error_equal_their_closed_form(known_bag):
    run = read_run(known_bag, WINDOW)
    err, om = run.metrics["tracking_error_deg"], run.metrics["omega0_deg_s"]
    n = K1 - K0 + 1
    assert err["count"] == n and om["count"] == n
    for j in range(4):
        mean, rms = sine_stats(C[j], A[j], P[j], W[j] * 1e-3, K0, n)
        assert abs(err["mean"][j] - mean) < 1e-9
        assert abs(err["rms"][j] - rms) < 1e-9
        assert abs(err["mean_abs"][j] - abs(mean)) < 1e-9  # |C| > A: e never changes sign
    mean, rms = sine_stats(OC, OA, OP, OW * 1e-3, K0, n)
    assert abs(om["mean"][0] - mean) < 1e-9 and abs(om["rms"][0] - rms) < 1e-9
    assert run.metrics["pairs"] == {"matched": STEPS, "unmatched": 0}


def test_figures_plot_the_known_signals(known_bag):
    run = read_run(known_bag, WINDOW, max_points=500)
    fig8 = figures.fig8_tracking_error([run]).figure
    assert len(fig8.axes) == 4
    for j, ax in enumerate(fig8.axes):
        (line,) = [ln for ln in ax.lines if ln.get_label() == run.label]
        t, y = np.asarray(line.get_xdata()), np.asarray(line.get_ydata())
        assert 250 <= len(t) <= 500
        assert np.max(np.abs(y - error_deg(t)[:, j])) < 1e-9
        assert t[0] == 0.0 and t[-1] > 2.9
        assert "[deg]" in ax.get_ylabel()
    (line,) = figures.fig9_spacecraft_angular_velocity([run]).figure.axes[0].lines
    t, y = np.asarray(line.get_xdata()), np.asarray(line.get_ydata())
    assert np.max(np.abs(y - omega_deg_s(t))) < 1e-9
    fig7 = figures.fig7_planned_joint_rates([run]).figure  # run_info says sw_rls
    t, y = (
        np.asarray(a)
        for a in (fig7.axes[3].lines[0].get_xdata(), fig7.axes[3].lines[0].get_ydata())
    )
    assert np.max(np.abs(y + np.sin(t))) < 1e-12  # q̇_d of joint 4, re-ordered by name
    assert "sw_rls" in fig7.axes[0].lines[0].get_label()
    _, ax_l, ax_p = figures.fig6_momentum([run]).figure.axes  # split, ΔL, ΔP
    assert np.allclose(ax_p.lines[0].get_ydata(), 0.0, atol=1e-12)  # P_x = 10 throughout
    t = np.asarray(ax_l.lines[1].get_xdata())
    assert np.max(np.abs(np.asarray(ax_l.lines[1].get_ydata()) + t)) < 1e-12  # L_o = 7 - t
    (line,) = figures.base_attitude([run]).figure.axes[0].lines  # α unwrapped past 180°
    t, y = np.asarray(line.get_xdata()), np.asarray(line.get_ydata())
    assert np.max(np.abs(y - np.degrees(0.4 * t))) < 1e-9
    th = figures.fig7_theta_hat([run]).figure.axes[0].lines
    assert np.max(np.abs(np.asarray(th[0].get_ydata()) - np.tanh(th[0].get_xdata()))) < 1e-12


def test_figures_are_written_as_non_empty_png(known_bag, tmp_path):
    run = read_run(known_bag, WINDOW, max_points=300)
    paths, notes = figures.write_figures([run], tmp_path, dpi=40)
    expected = {
        "fig6_momentum",
        "fig7_planned_joint_rates",
        "fig7_theta_hat",
        "fig8_tracking_error",
        "fig9_spacecraft_angular_velocity",
        "base_attitude",
        "joint_torques",
    }
    assert set(paths) == expected and notes == []
    for path in paths.values():
        data = path.read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 2000


def test_analysis_of_a_simulator_bag_equals_the_live_metrics(default_params, tmp_path):
    params = default_params.with_overrides(
        {"/**": {"run.duration": 0.5, "run.metrics_window": [0.1, 0.4]}}
    )
    result = Simulator(params).run(tmp_path)
    run = read_run(result.bag, (0.1, 0.4))
    for key in ("tracking_error_deg", "omega0_deg_s"):
        live, offline = result.metrics[key], run.metrics[key]
        assert offline["count"] == live["count"] == 301
        for stat in ("mean", "mean_abs", "rms", "max_abs"):
            assert np.max(np.abs(np.subtract(offline[stat], live[stat]))) < 1e-9, (key, stat)
    assert run.info["kind"] == "sim" and run.info_source == "topic"


def test_cli_writes_tables_as_markdown_csv_and_json_with_the_run_metadata(
    known_bag, tmp_path, capsys
):
    other = write_bag(
        tmp_path / "baseline-run",
        known_signals(1200),
        run_info("baseline", scheme="robust_elm", kind="graph"),
    )
    out = tmp_path / "out"
    rc = cli.main(
        [
            str(known_bag),
            str(other),
            "--window",
            "0.5",
            "2.5",
            "--paper",
            "--out",
            str(out),
            "--no-figures",
        ]
    )
    printed = capsys.readouterr().out
    assert rc == 0
    assert "git abc1234" in printed and "disturbance=7" in printed
    assert "config/synthetic.yaml (sha256" in printed and "mode lockstep" in printed
    assert "known (arns/theta/sw_rls, pso_elm)" in printed
    assert "paper S3 (robust ELM)" in printed and "paper S4 (proposed)" in printed
    rows = list(csv.DictReader((out / "tables.csv").open()))
    cell = next(
        r
        for r in rows
        if r["table"] == "table3" and r["row"] == "j2" and r["source"] == str(known_bag)
    )
    mean, _ = sine_stats(C[1], A[1], P[1], W[1] * 1e-3, K0, K1 - K0 + 1)
    assert abs(float(cell["value"]) - mean) < 1e-9
    paper = next(
        r for r in rows if r["table"] == "table4" and r["row"] == "j3" and r["source"] == "paper S4"
    )
    assert float(paper["value"]) == 0.151
    doc = json.loads((out / "summary.json").read_text())
    assert [r["run_info"]["name"] for r in doc["runs"]] == ["known", "baseline"]
    assert doc["runs"][1]["metrics"]["tracking_error_deg"]["count"] == 700  # 0.5..1.199 s
    assert "parameter_files_sha256" in doc["runs"][0]["run_info"]
    table6 = next(t for t in doc["tables"] if t["key"] == "table6")
    assert table6["values"][0][-1] == 0.378
    assert "## Inputs" in (out / "tables.md").read_text()


def test_labels_come_from_run_info_and_can_be_overridden(tmp_path, capsys):
    sig = known_signals(50)
    a = write_bag(tmp_path / "a", sig, run_info("same"))
    b = write_bag(tmp_path / "b", sig, run_info("same"))
    c = write_bag(tmp_path / "c", sig, None)
    assert (
        cli.main(
            [
                str(a),
                str(b),
                str(c),
                "--window",
                "0",
                "0.04",
                "--no-figures",
                "--label",
                "first",
                "--out",
                str(tmp_path / "o"),
            ]
        )
        == 0
    )
    doc = json.loads((tmp_path / "o" / "summary.json").read_text())
    assert [r["label"] for r in doc["runs"]] == ["first", "same (hold, pso_elm)", "c"]
    assert "no run metadata" in " ".join(doc["runs"][2]["notes"])


def test_metadata_summary_is_used_when_the_run_info_topic_is_missing(tmp_path):
    bag = write_bag(tmp_path / "r", known_signals(20), run_info("meta-only"), full_info=False)
    run = read_run(bag, (0.0, 1.0))
    assert run.info_source == "metadata" and run.info["seeds"] == {"disturbance": 7, "noise": 8}
    assert run.label == "meta-only"


def _truncate(bag: Path) -> None:
    f = next(bag.glob("*.mcap"))
    os.truncate(f, f.stat().st_size // 2)


def _corrupt(bag: Path) -> None:
    f = next(bag.glob("*.mcap"))
    data = bytearray(f.read_bytes())
    at = len(data) // 4  # inside the first chunk's messages
    data[at : at + 4096] = b"\xff" * 4096
    f.write_bytes(bytes(data))


def _unfinalize(bag: Path) -> None:
    (bag / "metadata.yaml").unlink()


def _bad_yaml(bag: Path) -> None:
    (bag / "metadata.yaml").write_text("rosbag2_bagfile_information: [unclosed\n")


@pytest.mark.parametrize(
    ("damage", "expect"),
    [
        (_truncate, "truncated"),
        (_corrupt, "corrupted"),
        (_unfinalize, "spacebot bag repair"),
        (_bad_yaml, "metadata.yaml"),
    ],
)
def test_a_damaged_bag_gives_a_clear_error_naming_the_file(tmp_path, capsys, damage, expect):
    bag = write_bag(tmp_path / "damaged-run", known_signals(1200), run_info("d"))
    damage(bag)
    rc = cli.main([str(bag), "--out", str(tmp_path / "o"), "--no-figures"])
    cap = capsys.readouterr()
    assert rc == 2
    assert str(bag) in cap.err and expect in cap.err
    assert "Traceback" not in cap.err + cap.out
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("kind", ["foreign_bag", "empty_dir", "text_file", "missing"])
def test_a_foreign_input_gives_a_clear_error_naming_the_file(tmp_path, capsys, kind):
    path = tmp_path / "input"
    if kind == "foreign_bag":
        write_foreign_bag(path)
    elif kind == "empty_dir":
        path.mkdir()
    elif kind == "text_file":
        path.write_text("not a bag\n")
    rc = cli.main([str(path), "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err
    assert rc == 2 and str(path) in err and "Traceback" not in err
    assert {
        "foreign_bag": "not a spacebot run",
        "empty_dir": "not a rosbag2",
        "text_file": "not a rosbag2",
        "missing": "no such file",
    }[kind] in err
    if kind == "foreign_bag":
        assert "/chatter" in err


def test_keep_going_analyses_the_good_bags_and_still_fails(known_bag, tmp_path, capsys):
    rc = cli.main(
        [
            str(known_bag),
            str(tmp_path / "nope"),
            "--keep-going",
            "--no-figures",
            "--window",
            "0.5",
            "2.5",
            "--out",
            str(tmp_path / "o"),
        ]
    )
    cap = capsys.readouterr()
    assert rc == 2 and "nope: no such file" in cap.err
    assert json.loads((tmp_path / "o" / "summary.json").read_text())["runs"][0]["label"]


def _peak(bag: Path, max_points: int | None) -> tuple[int, object]:
    """Peak traced memory (bytes) of read_run on ``bag``."""
    gc.collect()  # earlier tests' cyclic garbage must not be freed inside the measurement
    tracemalloc.start()
    try:
        run = read_run(bag, (0.0, 100.0), max_points=max_points)
        return tracemalloc.get_traced_memory()[1], run
    finally:
        tracemalloc.stop()


def test_memory_does_not_grow_with_bag_length_beyond_the_kept_arrays(tmp_path):
    # 64 unnamed joints: few objects to decode per message, yet 1 kB per kept sample
    n_joints, short, long_ = 64, 750, 3000
    k = np.arange(long_)
    q_d = np.outer(k * 1e-3, np.linspace(0.1, 1.0, n_joints))
    bags = {}
    for n in (short, long_):
        sig = Signals(k[:n] * DT_NS, q_d[:n] + 1e-3, q_d[:n], q_d[:n], names=[])
        bags[n] = write_bag(tmp_path / f"r{n}", sig, None, ref_delay_ns=2_500_000)
    (p_short, _), (p_long, run) = _peak(bags[short], 256), _peak(bags[long_], 256)
    assert run.metrics["tracking_error_deg"]["count"] == long_
    assert all(len(t) <= 256 for t, _ in run.series.values())
    assert run.peak_pending <= 3  # references lag 2.5 steps: a few unpaired states
    # Keeping the 2250 extra samples of e and q̇_d would take 2250 x 128 floats = 2.3 MB;
    # decimated, the 4x longer bag peaks where the short one does (both span several chunks).
    assert p_long - p_short < 300_000, (p_short, p_long)


def test_kept_series_keeps_stride_multiples_and_never_exceeds_its_cap():
    ks = KeptSeries(1, cap=64)
    for i in range(1000):
        ks.add(float(i), [i])
    assert ks.n <= 64 and ks.stride == 16
    assert np.array_equal(ks.t, np.arange(0, 1000, 16.0))
    vec = KeptSeries(1, cap=64)
    for lo in range(0, 1000, 137):
        t = np.arange(lo, min(lo + 137, 1000), dtype=float)
        vec.extend(t, t)
    assert np.array_equal(vec.t, ks.t) and np.array_equal(vec.x[:, 0], ks.t)


def test_paper_values_match_the_spec_tables():
    assert scheme_key("pso_elm") == scheme_key("proposed") == "S4"
    assert scheme_key("robust_elm") == "S3" and scheme_key("pd") is None
    assert SCHEMES["S2"].mean_error_deg[3] == -0.781
    assert SCHEMES["S1"].ms_omega_deg_s == 0.402
    tabs = build_tables([], ["S1", "S4"])
    assert [t.values[0] for t in tabs] == [
        [0.268, 0.117],
        [0.371, 0.374],
        [-0.217, -0.172],
        [0.402, 0.378],
    ]


def test_analysis_runs_without_rclpy_yaml_scipy_or_pinocchio(known_bag, tmp_path):
    code = (
        "import sys\n"
        "class Block:\n"
        "    def find_spec(self, name, path=None, target=None):\n"
        "        if name.split('.')[0] in {'rclpy', 'yaml', 'scipy', 'pinocchio'}:\n"
        "            raise ImportError('blocked ' + name)\n"
        "sys.meta_path.insert(0, Block())\n"
        "from spacebot_ros.analysis.cli import main\n"
        f"rc = main([{str(known_bag)!r}, '--out', {str(tmp_path)!r}, '--dpi', '30',"
        " '--max-points', '200'])\n"
        "print('RC', rc, sorted({'rclpy', 'yaml', 'scipy', 'pinocchio'} & set(sys.modules)))\n"
    )
    root = Path(__file__).resolve().parents[1]
    out = subprocess.run(
        [sys.executable, "-c", code],
        capture_output=True,
        text=True,
        timeout=120,
        cwd=root,
        env={**os.environ, "PYTHONPATH": str(root)},
    )
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip().endswith("RC 0 []"), out.stdout + out.stderr
    assert (tmp_path / "fig8_tracking_error.png").stat().st_size > 1000


def test_read_run_rejects_an_unfinalized_bag_with_the_repair_command(tmp_path):
    bag = write_bag(tmp_path / "killed", known_signals(10), None)
    _unfinalize(bag)
    with pytest.raises(AnalysisError) as exc:
        read_run(next(bag.glob("*.mcap")))
    assert exc.value.path == bag and f"spacebot bag repair {bag}" in exc.value.what


def test_fig7_is_drawn_only_for_runs_whose_planner_identifies(known_bag, tmp_path):
    holding = write_bag(tmp_path / "hold", known_signals(100), run_info("h"))  # hold + sw_rls key
    runs = [read_run(known_bag, WINDOW), read_run(holding, WINDOW)]
    fig = figures.fig7_planned_joint_rates(runs).figure
    assert [ln.get_label() for ln in fig.axes[0].lines] == [
        "known (arns/theta/sw_rls, pso_elm) [sw_rls]"
    ]
    res = figures.fig7_planned_joint_rates(runs[1:])
    assert res.figure is None and "Fig. 7 skipped" in res.notes[0]


@pytest.fixture(scope="module")
def graph_bag(tmp_path_factory) -> str:
    """A node-graph lockstep bag: SPACEBOT_GRAPH_BAG if given, else a 1 s run made here."""
    if os.environ.get("SPACEBOT_GRAPH_BAG"):
        return os.environ["SPACEBOT_GRAPH_BAG"]
    from graph_helpers import run_bringup

    run = run_bringup(tmp_path_factory.mktemp("graph"), "--duration", "1.0")
    assert run.returncode == 0 and run.bag is not None, run.explain()
    return str(run.bag)


def test_a_node_graph_lockstep_bag_gives_the_simulators_live_metrics(graph_bag):
    from spacebot_ros.params import ConfigError, load_params
    from spacebot_ros.params.schema import SCHEMA

    graph = read_run(graph_bag, (0.0, 1e9))
    assert graph.info["kind"] == "graph" and graph.info["mode"] == "lockstep"
    sections = {s: v for s, v in graph.info["parameters"].items() if s in SCHEMA}
    try:
        params = load_params([], sections)
    except ConfigError as exc:
        pytest.skip(f"the bag's parameters no longer validate: {exc}")
    lo, hi = 0.0, params.shared["run.duration"]  # the whole run, however short
    params = params.with_overrides({"/**": {"run.metrics_window": [lo, hi]}})
    live = Simulator(params).run(None).metrics
    offline = read_run(graph_bag, (lo, hi)).metrics
    for key in ("tracking_error_deg", "omega0_deg_s"):
        assert offline[key]["count"] == live[key]["count"] > 0
        for stat in ("mean", "mean_abs", "rms", "max_abs"):
            assert np.max(np.abs(np.subtract(offline[key][stat], live[key][stat]))) < 1e-9
