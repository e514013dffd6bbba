"""After a hard kill of the writer, `spacebot bag repair` recovers what reached the disk."""

import subprocess
import sys
import textwrap

from rosbags.highlevel import AnyReader

WRITER = textwrap.dedent("""
    import os, signal, sys
    from spacebot_ros.bag import encode
    from spacebot_ros.bag.topics import TopicSpec
    from spacebot_ros.bag.writer import RunBag
    bag = RunBag(sys.argv[1], encode.TYPESTORE)
    spec = TopicSpec("/test/blob", "std_msgs/msg/String")
    bag.add_topic(spec)
    for k in range(int(sys.argv[2])):
        bag.write(spec.name, k * 1000, encode.string(f"{k:06d}" + "x" * 10_000))
    os.kill(os.getpid(), signal.SIGKILL)
""")


def _kill_mid_write(tmp_path, count):
    run = tmp_path / "run"
    proc = subprocess.run([sys.executable, "-c", WRITER, str(run), str(count)], timeout=120)
    assert proc.returncode == -9
    assert not (run / "metadata.yaml").exists()
    return run


def test_repair_recovers_the_complete_chunks_after_sigkill(tmp_path):
    written = 500  # ~5 MB: several 1 MiB chunks reach the disk, the last one does not
    run = _kill_mid_write(tmp_path, written)
    out = subprocess.run([sys.executable, "-m", "spacebot_ros.cli", "bag", "repair", str(run)],
                         capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert "recovered" in out.stdout
    assert (run / "metadata.yaml").is_file()
    assert (run / "damaged" / "run.mcap").is_file()  # the damaged original is kept
    with AnyReader([run]) as reader:
        texts = [reader.deserialize(raw, c.msgtype).data for c, _, raw in reader.messages()]
    recovered = len(texts)
    assert 0 < recovered < written
    assert f"recovered {recovered} messages" in out.stdout
    # The recovered messages are exactly the first ones written, in order.
    assert [t[:6] for t in texts] == [f"{k:06d}" for k in range(recovered)]


def test_repair_leaves_a_good_bag_alone(tmp_path, default_params):
    from spacebot_ros.sim.simulator import Simulator

    bag = Simulator(default_params.with_overrides({"/**": {"run.duration": 0.01}})).run(
        tmp_path).bag
    out = subprocess.run([sys.executable, "-m", "spacebot_ros.cli", "bag", "repair", str(bag)],
                         capture_output=True, text=True, timeout=120)
    assert out.returncode == 0 and "nothing to repair" in out.stdout
    assert not (bag / "damaged").exists()


def test_repair_of_a_directory_without_mcap_is_a_clear_error(tmp_path):
    out = subprocess.run([sys.executable, "-m", "spacebot_ros.cli", "bag", "repair",
                          str(tmp_path)], capture_output=True, text=True, timeout=120)
    # bad input (no run directory): exit 2, as for every command
    assert out.returncode == 2 and "no .mcap file" in out.stderr and "Traceback" not in out.stderr
