"""The ``pantomime`` command line: one entry point, one module per subcommand.

Each subcommand lives in its own module exposing ``configure(parser)``, ``run(args) -> int``
and ``EXAMPLE`` (the line its ``--help`` ends with); it is imported only when invoked, so
``pantomime recognise`` never loads zenoh or mavsdk. ``--help`` shows every option's
default (:mod:`contract.command_line`).
"""

from __future__ import annotations

import argparse
import importlib
import signal
import sys

from contract.command_line import HelpFormatter, present

SUMMARY = (
    "pantomime: fly a drone by miming what it should do. Start with `pantomime demo` (no "
    "camera needed), then `pantomime live --camera 0` (your webcam and a simulated drone)."
)

# name -> (module, one-line help)
SUBCOMMANDS: dict[str, tuple[str, str]] = {
    "recognise": ("cli.recognise", "print the behaviour recognised over time in recordings"),
    "enrol": ("cli.enrol", "optional: add a person's own takes of each behaviour, for them only"),
    "demo": ("cli.demo", "run the embedded demo (scripted mime -> recogniser -> ...)"),
    "live": ("cli.live", "the whole product with a webcam: sim, service and camera tracker"),
    "sim": ("sim.cli", "run simulated MAVLink quadrotors, or record their behaviours"),
    "eval": ("cli.eval", "evaluate the recogniser on recorded gestures"),
    "reproduce": ("cli.reproduce", "reproduce the thesis's chapter-2 tables"),
    "serve": ("service.main", "run the service: Zenoh in, REST and Zenoh out, drone control"),
    "router": ("service.router", "run a Zenoh router that lets in only who may fly"),
    "publish": ("tracker.cli", "be a tracker: publish recordings or a scripted mime on Zenoh"),
    "track": ("tracker.track_cmd", "track a person on a camera or video, publish joints on Zenoh"),
}


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    parser = argparse.ArgumentParser(
        prog="pantomime",
        description=SUMMARY,
        formatter_class=HelpFormatter,
        epilog="`pantomime COMMAND --help` shows a command's options, defaults and an example.",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name, (_, summary) in SUBCOMMANDS.items():
        sub.add_parser(name, help=summary, add_help=False)
    if not argv or argv[0] not in SUBCOMMANDS:
        args = parser.parse_args(argv)  # prints help or the error for an unknown command
        parser.print_help()
        return 2
    name = argv[0]
    module_name, summary = SUBCOMMANDS[name]
    try:
        module = importlib.import_module(module_name)
    except ModuleNotFoundError as error:
        print(f"pantomime {name}: not available ({error})", file=sys.stderr)
        return 2
    # SIGTERM stops every subcommand as Ctrl-C does (serve and router install their own):
    # a process with no handler that runs as PID 1, in a container, would ignore it.
    signal.signal(signal.SIGTERM, signal.default_int_handler)
    command = argparse.ArgumentParser(prog=f"pantomime {name}", description=summary)
    module.configure(command)
    present(command, getattr(module, "EXAMPLE", None), getattr(module, "SUB_EXAMPLES", None))
    args = command.parse_args(argv[1:])
    return int(module.run(args) or 0)


if __name__ == "__main__":
    raise SystemExit(main())
