"""Every ``--help`` shows its defaults and an example; ``pantomime --help`` says where to start."""

from __future__ import annotations

import argparse
import importlib

import pytest

from cli.main import SUBCOMMANDS
from cli.main import main as pantomime
from contract.command_line import present


def test_pantomime_help_says_in_one_line_what_it_does_and_where_to_start(capsys) -> None:
    with pytest.raises(SystemExit):
        pantomime(["--help"])
    out = capsys.readouterr().out
    first = out.split("\n\n")[1].strip()  # the line after the usage
    assert "\n" not in first
    assert "fly a drone by miming" in first
    assert "pantomime demo" in first and "pantomime live --camera 0" in first
    assert "``" not in out  # no reST markup


@pytest.mark.parametrize("name", sorted(SUBCOMMANDS))
def test_every_command_help_shows_its_defaults_and_an_example(name, capsys) -> None:
    with pytest.raises(SystemExit) as done:
        pantomime([name, "--help"])
    assert done.value.code == 0
    out = capsys.readouterr().out
    example = out.split("example:\n", 1)[1].strip()
    assert example.startswith(f"pantomime {name}")
    # every option with a default says it (the parser itself is the reference)
    module = importlib.import_module(SUBCOMMANDS[name][0])
    parser = argparse.ArgumentParser(prog=f"pantomime {name}")
    module.configure(parser)
    with_defaults = [
        a
        for a in parser._actions
        if a.option_strings
        and a.help is not argparse.SUPPRESS
        and a.default not in (None, False, argparse.SUPPRESS)
        and not isinstance(a, argparse._HelpAction)
    ]
    flat = " ".join(out.split())
    for action in with_defaults:
        assert f"(default: {action.default})" in flat or "default" in (action.help or ""), (
            name,
            action.option_strings,
        )


def test_an_example_is_runnable_as_written(capsys) -> None:
    """The examples parse: each one's options exist (a typo'd example is worse than none)."""
    for name, (module_name, _) in SUBCOMMANDS.items():
        module = importlib.import_module(module_name)
        parser = argparse.ArgumentParser(prog=f"pantomime {name}")
        module.configure(parser)
        present(parser, module.EXAMPLE)
        words = module.EXAMPLE.split()[2:]
        parser.parse_args(words)  # SystemExit (a failure) on an unknown option


def test_track_train_help_shows_defaults_and_an_example(capsys) -> None:
    with pytest.raises(SystemExit):
        pantomime(["track", "train", "--help"])
    out = capsys.readouterr().out
    assert "(default: 0)" in " ".join(out.split())  # --seed
    assert "example:\n  pantomime track train" in out
