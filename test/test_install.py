"""A pip install into a fresh venv is a correct ament package with runnable lib/ executables."""

import os
import shutil
import subprocess
import sys
import sysconfig
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def fresh_prefix(tmp_path_factory) -> Path:
    """A new venv with spacebot_ros pip-installed (non-editable); its dependencies are borrowed
    from the running environment through a .pth line, so the test needs no network."""
    work = tmp_path_factory.mktemp("fresh")
    venv = work / "venv"
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(venv)], check=True)
    # Build from a copy: setuptools writes build/ into the source tree, and two builds sharing
    # it (parallel test runs) would mix their outputs.
    src = work / "src"
    shutil.copytree(ROOT, src, ignore=shutil.ignore_patterns(
        ".venv", ".git", "bags", "build", "*.egg-info", "__pycache__", ".pytest_cache",
        ".hypothesis", ".ruff_cache"))
    subprocess.run([sys.executable, "-m", "pip", "wheel", "-q", "--no-deps",
                    "--no-build-isolation", "-w", str(work / "dist"), str(src)],
                   check=True, timeout=300)
    wheel = next((work / "dist").glob("spacebot_ros-*.whl"))
    subprocess.run([sys.executable, "-m", "pip", "--python", str(venv / "bin" / "python"),
                    "install", "-q", "--no-deps", str(wheel)], check=True, timeout=300)
    site = next((venv / "lib").glob("python3*/site-packages"))
    (site / "borrowed_deps.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")
    return venv


def test_ament_marker_package_xml_and_config_are_installed(fresh_prefix):
    share = fresh_prefix / "share"
    assert (share / "ament_index" / "resource_index" / "packages" / "spacebot_ros").is_file()
    assert (share / "spacebot_ros" / "package.xml").read_text().count("<name>spacebot_ros") == 1
    assert (share / "spacebot_ros" / "config" / "default.yaml").is_file()


def test_ament_index_finds_the_package(fresh_prefix):
    env = {**os.environ, "AMENT_PREFIX_PATH": str(fresh_prefix)}
    out = subprocess.run(
        [str(fresh_prefix / "bin" / "python"), "-c",
         "from ament_index_python.packages import get_package_share_directory as g;"
         "print(g('spacebot_ros'))"], env=env, capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    assert Path(out.stdout.strip()) == fresh_prefix / "share" / "spacebot_ros"


def test_every_console_script_has_a_ros2_run_launcher_that_runs(fresh_prefix):
    sys.path.insert(0, str(ROOT))
    from setup_entries import CONSOLE  # noqa: PLC0415

    lib = fresh_prefix / "lib" / "spacebot_ros"
    launchers = {p.name for p in lib.iterdir()}
    expected = {name.removeprefix("spacebot-") for name in CONSOLE if name != "spacebot"}
    assert expected <= launchers, expected - launchers
    env = {k: v for k, v in os.environ.items() if k != "AMENT_PREFIX_PATH"}
    for exe in sorted(expected):
        path = lib / exe
        assert os.access(path, os.X_OK), path
        out = subprocess.run([str(path), "--help"], capture_output=True, text=True, timeout=60,
                             env=env)
        assert out.returncode == 0, (exe, out.stderr)
        assert "usage" in out.stdout.lower(), exe


@pytest.mark.parametrize("order", ["spacebot_ros first", "numpy first"])
def test_a_process_of_this_package_runs_one_blas_thread(order):
    """OpenBLAS's helper threads spin after each call and burn the other core (the package
    docstring): a process of this package has one BLAS thread, whether numpy loaded before it
    (threadpoolctl) or after (OPENBLAS_NUM_THREADS, which its child processes inherit too)."""
    first = "import spacebot_ros, numpy" if order == "spacebot_ros first" else \
        "import numpy, spacebot_ros"
    code = (f"{first}; import scipy.linalg, os; from threadpoolctl import threadpool_info; "
            "print(sorted({p['num_threads'] for p in threadpool_info() "
            "if p['user_api'] == 'blas'}), os.environ['OPENBLAS_NUM_THREADS'])")
    env = {k: v for k, v in os.environ.items() if k != "OPENBLAS_NUM_THREADS"}
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                         check=True).stdout.split()
    assert out == ["[1]", "1"], out
