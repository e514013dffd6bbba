"""3-D payload draws for sweeps (sweep/vector_draws.py, issue 24) and the payload orientation
key they feed (``payload.rpy``): every drawn payload is a rigid body the loader accepts, the
directions and orientations favour no axis, and a spec with these axes expands to validated
cases whose plant holds the body drawn. Pure: no ROS, no run."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml

from spacebot_ros.description import rpy_matrix
from spacebot_ros.params import ConfigError, load_params
from spacebot_ros.sweep import vector_draws
from spacebot_ros.sweep.spec import load_spec

ROOT = Path(__file__).resolve().parents[1]


def test_shell_draws_lengths_in_range_and_no_preferred_direction():
    rng = np.random.default_rng(1)
    v = np.array([vector_draws.shell(rng, 0.1, 1.0) for _ in range(4000)])
    r = np.linalg.norm(v, axis=1)
    assert r.min() >= 0.1 and r.max() <= 1.0
    unit = v / r[:, None]
    assert np.abs(unit.mean(axis=0)).max() < 0.05  # uniform on the sphere: mean ~0
    assert np.allclose(np.cov(unit.T), np.eye(3) / 3, atol=0.03)


def test_box_moments_always_satisfy_the_triangle_inequality():
    rng = np.random.default_rng(2)
    for _ in range(2000):
        m = sorted(vector_draws.box(rng, 0.05, 2.0))
        assert m[0] > 0 and m[2] <= m[0] + m[1] + 1e-15


def test_rotation_is_uniform_on_so3_and_rpy_of_inverts_rpy_matrix():
    rng = np.random.default_rng(3)
    rs = [rpy_matrix(vector_draws.rotation(rng)) for _ in range(4000)]
    for r in rs[:50]:
        assert np.allclose(r @ r.T, np.eye(3), atol=1e-12) and np.linalg.det(r) > 0
        assert np.allclose(rpy_matrix(vector_draws.rpy_of(r)), r, atol=1e-12)
    # Haar measure: E[R] = 0 (uniform roll-pitch-yaw angles would not give this)
    assert np.abs(np.mean(rs, axis=0)).max() < 0.04
    gimbal = rpy_matrix([0.3, np.pi / 2, -0.2])
    assert np.allclose(rpy_matrix(vector_draws.rpy_of(gimbal)), gimbal, atol=1e-9)


def test_payload_rpy_turns_the_principal_axes_of_the_plants_payload():
    from spacebot_ros.dynamics.urdf_plant import UrdfPlant

    rpy = [0.4, -0.7, 1.2]
    params = load_params([ROOT / "config" / "default.yaml",
                          ROOT / "config" / "robots" / "spatial7.yaml"],
                         {"plant": {"payload.rpy": rpy, "payload.inertia_xyz": [1.0, 2.0, 2.5]}})
    plant = UrdfPlant(params.node("plant"))
    r = rpy_matrix(rpy)
    assert np.allclose(plant.payload_inertia, r @ np.diag([1.0, 2.0, 2.5]) @ r.T, atol=1e-14)
    assert np.allclose(np.linalg.eigvalsh(plant.payload_inertia), [1.0, 2.0, 2.5])


def _spec(tmp_path: Path, axes: dict) -> Path:
    body = {"sweep": {"name": "v", "base": [str(ROOT / "config" / "default.yaml"),
                                            str(ROOT / "config" / "robots" / "spatial7.yaml")],
                      "set": {"run.duration": 1.0},
                      "monte_carlo": {"samples": 40, "seed": 7, "axes": axes}}}
    path = tmp_path / "v.yaml"
    path.write_text(yaml.safe_dump(body))
    return path


def test_a_spec_draws_3d_payloads_that_every_case_holds(tmp_path):
    spec = load_spec(_spec(tmp_path, {
        "plant:payload.mass": {"uniform": [1.0, 70.0]},
        "plant:payload.com": {"shell": [0.1, 1.0]},
        "plant:payload.inertia_xyz": {"box": [0.1, 1.0], "relative": "plant:payload.mass"},
        "plant:payload.rpy": {"rotation": "uniform"}}))
    assert len(spec.cases) == 40
    for case in spec.cases:
        plant = case.params.values["plant"]
        m = case.axes["plant:payload.mass"]
        assert plant["payload.mass"] == m
        assert 0.1 <= np.linalg.norm(plant["payload.com"]) <= 1.0
        moments = np.array(plant["payload.inertia_xyz"]) / m  # per unit mass: a box's
        assert np.all(moments >= 2 * 0.1**2 / 12 - 1e-15) and np.all(moments <= 2 / 12)
        assert plant["payload.rpy"] == case.axes["plant:payload.rpy"]


@pytest.mark.parametrize("axes, needle", [
    ({"plant:payload.mass": {"shell": [0.1, 1.0]}}, "draws a 3-vector"),
    ({"plant:payload.com": {"shell": [1.0, 0.1]}}, "low <= high"),
    ({"plant:payload.inertia_xyz": {"box": [0.0, 1.0]}}, "0 < low"),
    ({"plant:payload.rpy": {"rotation": "gaussian"}}, "allowed: uniform"),
])
def test_bad_vector_draws_are_refused(tmp_path, axes, needle):
    with pytest.raises(ConfigError) as exc:
        load_spec(_spec(tmp_path, axes))
    assert needle in str(exc.value)


def test_the_report_draws_a_3d_payload_by_its_distance_and_largest_moment():
    """Sweep tables hold vectors as JSON: the report draws |payload.com| and the largest
    principal moment, and leaves the orientation out of the figures (no trend to see)."""
    from spacebot_ros.sweep import report as rep

    rows = [{"preset": "s5", "status": "ok", "payload_mass_kg": 10.0,
             "p:plant:payload.mass": 10.0, "p:plant:payload.com": "[0.3, 0.0, -0.4]",
             "p:plant:payload.inertia_xyz": "[0.5, 1.5, 1.25]",
             "p:plant:payload.rpy": "[0.1, 0.2, 0.3]", "err_rms_max": 0.01,
             "omega0_mean_abs": 0.001}]
    assert rep.axis_value(rows[0], "p:plant:payload.com") == pytest.approx(0.5)
    assert rep.axis_value(rows[0], "p:plant:payload.inertia_xyz") == 1.5
    assert not rep.categorical(rows, "p:plant:payload.com")
    assert "p:plant:payload.rpy" not in rep.figure_axes(rows)
    assert rep.axis_label("p:plant:payload.com") == "|payload.com| (m)"
