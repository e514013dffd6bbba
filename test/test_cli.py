"""The ``spacebot`` front door: an unknown command is named, with the allowed ones (exit 2)."""

from spacebot_ros.cli import COMMANDS, main


def test_an_unknown_command_is_named_with_the_allowed_ones(capsys):
    assert main(["frobnicate"]) == 2
    err = capsys.readouterr().err
    assert "unknown command 'frobnicate'" in err
    assert all(c in err for c in COMMANDS)


def test_help_exits_0_and_names_every_command(capsys):
    assert main(["--help"]) == 0
    out = capsys.readouterr().out
    assert all(c in out for c in COMMANDS) and "issue" not in out


def test_bag_repair_of_a_directory_that_is_no_run_is_bad_input(tmp_path, capsys):
    """Exit 2 for a path that is not a run directory (bad input), as every other command."""
    assert main(["bag", "repair", str(tmp_path)]) == 2
    assert "no .mcap file" in capsys.readouterr().err
    assert main(["bag", "repair", str(tmp_path / "missing")]) == 2


def test_a_sweep_report_of_a_missing_directory_is_bad_input(tmp_path, capsys):
    assert main(["sweep", "--report", str(tmp_path / "nowhere")]) == 2
    assert "no such directory" in capsys.readouterr().err
