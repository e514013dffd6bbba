"""Layering stays honest: the core and the analysis never import rclpy."""

import ast
import subprocess
import sys
from pathlib import Path

import pytest

PKG = Path(__file__).resolve().parents[1] / "spacebot_ros"
PURE = ["core", "params", "bag", "sim", "analysis"]


def _imports(path: Path) -> set[str]:
    tree = ast.parse(path.read_text())
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names |= {a.name.split(".")[0] for a in node.names}
        elif isinstance(node, ast.ImportFrom) and node.module:
            names.add(node.module.split(".")[0])
    return names


@pytest.mark.parametrize("sub", PURE)
def test_pure_layers_have_no_rclpy_import(sub):
    files = list((PKG / sub).rglob("*.py"))
    offenders = [str(f) for f in files if "rclpy" in _imports(f)]
    assert not offenders, offenders


def test_importing_the_simulator_loads_no_rclpy():
    code = ("import sys, spacebot_ros.sim.simulator, spacebot_ros.core.plant;"
            "print('rclpy' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=60, check=True)
    assert out.stdout.strip() == "False"
