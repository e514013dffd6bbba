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
