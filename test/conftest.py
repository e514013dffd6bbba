"""Shared fixtures: the default parameters, and helpers to write parameter files."""

from pathlib import Path

import pytest

from spacebot_ros.params import Params, load_params

ROOT = Path(__file__).resolve().parents[1]
DEFAULT_YAML = ROOT / "config" / "default.yaml"


@pytest.fixture
def default_params() -> Params:
    return load_params([DEFAULT_YAML])
