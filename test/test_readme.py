"""README's code runs as written, and its topic table lists every topic a bag can hold.

Each ```python block is run, in order, as its own program in a scratch directory that has
the checkout's config/ (as a reader's clone has) and a bag from `spacebot-sim` (as a reader
who ran `make sim` first has). A block that stops running fails here, not for a user.
"""

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text(encoding="utf-8")
BLOCKS = re.findall(r"```python\n(.*?)```", README, re.S)


@pytest.fixture(scope="module")
def scratch(tmp_path_factory) -> Path:
    work = tmp_path_factory.mktemp("readme")
    (work / "config").symlink_to(ROOT / "config")
    out = subprocess.run([sys.executable, "-m", "spacebot_ros.cli", "sim", "-q", "--duration",
                          "0.5", "--bag-root", str(work / "bags")], capture_output=True,
                         text=True, timeout=300, cwd=work)
    assert out.returncode == 0, out.stderr
    return work


def test_readme_has_python_blocks():
    assert len(BLOCKS) >= 3


@pytest.mark.parametrize("index", range(len(BLOCKS)))
def test_readme_python_block_runs_as_written(scratch, index):
    env = {**os.environ, "PYTHONPATH": str(ROOT), "MPLBACKEND": "Agg"}
    out = subprocess.run([sys.executable, "-c", BLOCKS[index]], capture_output=True, text=True,
                         timeout=600, cwd=scratch, env=env)
    assert out.returncode == 0, f"README block {index}:\n{BLOCKS[index]}\n{out.stderr}"


def test_readme_topic_table_lists_every_topic_of_the_graph_and_the_simulator():
    from spacebot_ros.bag.topics import GRAPH_TOPICS

    rows = {m.group(1) for m in re.finditer(r"^\| `([^`]+)` \| `[^`]+/msg/[^`]+` \|", README,
                                             re.M)}
    missing = {spec.name for spec in GRAPH_TOPICS.values()} - rows
    assert not missing, f"README's Recordings table lacks {sorted(missing)}"


def test_readme_and_docs_stand_alone():
    """No reference to files outside the repository (the design spec) or to missing docs."""
    texts = {p: p.read_text(encoding="utf-8")
             for p in [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md")),
                       *sorted((ROOT / "config").rglob("*.yaml")),
                       *sorted((ROOT / "spacebot_ros").rglob("*.py"))]}
    for path, text in texts.items():
        assert not re.search(r"\bspec (§|section)", text), path
        for ref in re.findall(r"\bdocs/[\w./-]+\.md", text):
            assert (ROOT / ref).is_file(), f"{path.name} points to {ref}, which does not exist"
