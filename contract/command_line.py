"""How every ``pantomime`` command line presents itself: its defaults and an example.

The command line is part of the contract with a user as the payloads are with a program:
``pantomime X --help`` lists every option with its default and ends with an example to
copy. Each command module gives its example as ``EXAMPLE`` (and ``SUB_EXAMPLES`` for its
sub-commands); :func:`present` applies both to a parser and to the sub-commands under it.
"""

from __future__ import annotations

import argparse


class HelpFormatter(argparse.RawDescriptionHelpFormatter):
    """Descriptions and examples laid out as written (examples are lines to copy)."""


def _says_default(action: argparse.Action) -> bool:
    default = action.default
    return not (
        default is None
        or default is False
        or default is argparse.SUPPRESS
        or isinstance(action, argparse._HelpAction | argparse._SubParsersAction)
        or "%(default)" in (action.help or "")
        or "default" in (action.help or "")  # the help text says it in its own words
    )


def present(
    parser: argparse.ArgumentParser, example: str | None, sub_examples: dict | None = None
) -> None:
    """Give ``parser`` the help layout, every option's default in its help, and end its help
    with ``example``; its sub-commands' parsers too, each with its example from
    ``sub_examples`` (name -> example)."""
    parser.formatter_class = HelpFormatter
    if example:
        parser.epilog = f"example:\n  {example}"
    for action in parser._actions:
        if action.help is not argparse.SUPPRESS and _says_default(action):
            action.help = f"{action.help or ''} (default: %(default)s)".lstrip()
        if isinstance(action, argparse._SubParsersAction):
            for name, child in action.choices.items():
                present(child, (sub_examples or {}).get(name))
