"""A checkout runs its own code and files (no stale installed copy) and bags name its revision."""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
from rosbags.highlevel import AnyReader

ROOT = Path(__file__).resolve().parents[1]
BOOTSTRAPPED = os.environ.get("SPACEBOT_VENV") and (
    Path(os.environ["SPACEBOT_VENV"]).resolve() == Path(sys.prefix).resolve())


@pytest.mark.skipif(not BOOTSTRAPPED, reason="runs in the venv scripts/bootstrap.sh made")
def test_the_venv_imports_the_checkouts_package_and_reads_its_config():
    code = ("import spacebot_ros, spacebot_ros.paths as p;"
            "print(spacebot_ros.__file__); print(p.default_params_file().resolve())")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=60, cwd="/", env={**os.environ, "PYTHONPATH": ""})
    assert out.returncode == 0, out.stderr
    pkg, config = out.stdout.split()
    assert Path(pkg).resolve() == ROOT / "spacebot_ros" / "__init__.py"
    assert Path(config) == ROOT / "config" / "default.yaml"


@pytest.mark.skipif(not BOOTSTRAPPED, reason="runs in the venv scripts/bootstrap.sh made")
def test_every_run_prints_the_parameter_files_it_read(tmp_path):
    sim = Path(sys.prefix) / "bin" / "spacebot-sim"
    out = subprocess.run([str(sim), "--duration", "0.01", "--no-bag"], capture_output=True,
                         text=True, timeout=120, cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    assert f"parameter files: {ROOT / 'config' / 'default.yaml'}" in out.stderr


@pytest.mark.skipif(not (ROOT / ".git").exists(), reason="not a git checkout")
def test_a_bag_names_the_git_revision_of_the_checkout(tmp_path):
    from spacebot_ros.params import load_params
    from spacebot_ros.sim.simulator import Simulator

    params = load_params([ROOT / "config" / "default.yaml"], {"/**": {"run.duration": 0.01}})
    result = Simulator(params).run(str(tmp_path))
    with AnyReader([Path(result.bag)]) as reader:
        conn = next(c for c in reader.connections if c.topic == "/spacebot/run_info")
        _, _, raw = next(reader.messages(connections=[conn]))
        info = json.loads(reader.deserialize(raw, conn.msgtype).data)
    head = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "HEAD"], capture_output=True,
                          text=True, check=True).stdout.strip()
    assert info["git_commit"] == head
    assert info["git_revision"]  # git describe --always --dirty: never empty in a checkout


def test_what_the_package_build_needs_is_a_runtime_requirement():
    """bootstrap builds the package with --no-build-isolation, so setuptools and wheel must
    come with requirements.txt (a user installing only that file could not build it)."""
    names = {line.split("==")[0].strip().lower()
             for line in (ROOT / "requirements.txt").read_text().splitlines()
             if line.strip() and not line.startswith("#")}
    assert {"setuptools", "wheel"} <= names
