"""``pantomime sim`` / ``python -m sim``: run simulated vehicles, or record their behaviours.

Subcommands: ``run`` (the default) starts vehicles on UDP; ``record`` flies the behaviour
library in-process and writes it in the project's recording format. This module only maps
flags onto :class:`sim.SimSettings` / :class:`sim.record.RecordSettings` and calls ``main``.
"""

from __future__ import annotations

import argparse
import logging
from pathlib import Path

from contract.signing import read_key

from .px4_types import FAILSAFE_ACTIONS
from .record import BEHAVIOURS, RecordSettings
from .record import main as record_main
from .runner import SimSettings
from .runner import main as run_main


def _wind(text: str) -> tuple[float, float]:
    try:
        north, east = (float(x) for x in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"wind must be 'NORTH,EAST' in m/s (e.g. 2,-1), got {text!r}"
        ) from None
    return north, east


def _add_run_options(parser: argparse.ArgumentParser, with_defaults: bool = True) -> None:
    d = SimSettings()
    if not with_defaults:
        # Under "run": options given before the subcommand keep their values.
        d = _Suppressed()  # type: ignore[assignment]
    g = parser.add_argument_group("vehicles")
    g.add_argument("--vehicles", type=int, default=d.vehicles, help="how many (default 1)")
    g.add_argument(
        "--base-port",
        type=int,
        default=d.base_port,
        help="vehicle i sends to HOST:BASE_PORT+i, where MAVSDK listens (default 14540)",
    )
    g.add_argument("--host", default=d.host, help="where the ground station is (127.0.0.1)")
    g.add_argument(
        "--bind-base-port",
        type=int,
        default=d.bind_base_port,
        help="local UDP port of vehicle 0, +i for the others (default: any free port)",
    )
    g.add_argument("--sysid", type=int, default=d.sysid, help="system id of vehicle 0 (1)")
    g.add_argument(
        "--speed",
        type=float,
        default=d.speed,
        help="simulated seconds per wall second; 1 = real time, 0 = as fast as possible",
    )
    g.add_argument("--seed", type=int, default=d.seed)
    g.add_argument("--log", type=Path, default=d.log, help="write a CSV flight log here")
    g.add_argument("--log-rate", type=float, default=d.log_rate, help="log rows per sim s")
    g.add_argument("--wind", type=_wind, default=d.wind, metavar="N,E", help="mean wind, m/s (0,0)")
    g.add_argument("--gust", type=float, default=d.wind_gust, help="gust std, m/s (0)")
    g.add_argument("--noise", action="store_true", help="estimator noise and drift")
    g.add_argument(
        "--ready-after",
        type=float,
        default=d.estimator_ready_s,
        help="seconds until the estimator is ready and arming allowed (PX4: ~3.5)",
    )
    g.add_argument("--battery", type=float, default=d.battery, help="initial charge 0..1")
    g.add_argument(
        "--start-in-air",
        type=float,
        default=d.start_height,
        metavar="HEIGHT",
        help="start armed, hovering HEIGHT m above home (tests of a vehicle in flight)",
    )
    g.add_argument("--duration", type=float, default=d.duration, help="stop after this many s")
    g.add_argument(
        "--signing-key-file",
        type=Path,
        default=getattr(d, "signing_key_file", None),
        help="MAVLink 2 signing: a file of 64 hex digits; then unsigned messages are refused",
    )
    f = parser.add_argument_group("failsafes")
    f.add_argument("--gcs-loss", choices=FAILSAFE_ACTIONS, default=d.gcs_loss_action)
    f.add_argument("--gcs-loss-timeout", type=float, default=d.gcs_loss_timeout_s)
    f.add_argument("--offboard-loss", choices=FAILSAFE_ACTIONS, default=d.offboard_loss_action)
    f.add_argument("--offboard-loss-timeout", type=float, default=d.offboard_loss_timeout_s)
    f.add_argument(
        "--geofence-radius", type=float, default=d.geofence_radius, help="metres from home"
    )
    f.add_argument(
        "--geofence-altitude", type=float, default=d.geofence_altitude, help="metres above home"
    )
    f.add_argument("--geofence-action", choices=("hold", "land"), default=d.geofence_action)


class _Suppressed:
    """Stands in for the defaults: every attribute is ``argparse.SUPPRESS``."""

    def __getattr__(self, name: str) -> str:
        return argparse.SUPPRESS


EXAMPLE = "pantomime sim --vehicles 2"
SUB_EXAMPLES = {
    "run": "pantomime sim run --vehicles 2 --wind 3,0",
    "record": "pantomime sim record --out library/ --per-behaviour 20",
}


def configure(parser: argparse.ArgumentParser) -> None:
    """Add the ``run`` (default) and ``record`` subcommands to ``parser``."""
    _add_run_options(parser)  # flags without a subcommand mean "run"
    parser.add_argument("-v", "--verbose", action="store_true")
    sub = parser.add_subparsers(dest="sim_command", metavar="{run,record}")
    run = sub.add_parser("run", help="start vehicles on UDP (default)")
    _add_run_options(run, with_defaults=False)
    record = sub.add_parser("record", help="fly the behaviour library and save it")
    d = RecordSettings()
    record.add_argument("--out", type=Path, default=d.out, help="recording folder to write")
    record.add_argument("--per-behaviour", type=int, default=d.per_behaviour)
    record.add_argument("--seed", type=int, default=d.seed)
    record.add_argument("--rate", type=float, default=d.rate, help="samples per second")
    record.add_argument("--behaviours", nargs="+", choices=BEHAVIOURS, default=list(BEHAVIOURS))
    record.add_argument("--overwrite", action="store_true", help="replace an existing library")


def run(args: argparse.Namespace) -> int:
    logging.basicConfig(level=logging.DEBUG if getattr(args, "verbose", False) else logging.INFO)
    if getattr(args, "sim_command", None) == "record":
        return record_main(
            RecordSettings(
                out=args.out,
                per_behaviour=args.per_behaviour,
                seed=args.seed,
                rate=args.rate,
                behaviours=tuple(args.behaviours),
                overwrite=args.overwrite,
            )
        )
    settings = SimSettings(
        vehicles=args.vehicles,
        base_port=args.base_port,
        host=args.host,
        bind_base_port=args.bind_base_port,
        sysid=args.sysid,
        speed=args.speed,
        seed=args.seed,
        log=args.log,
        log_rate=args.log_rate,
        wind=args.wind,
        wind_gust=args.gust,
        noise=args.noise,
        estimator_ready_s=args.ready_after,
        battery=args.battery,
        start_height=args.start_in_air,
        gcs_loss_action=args.gcs_loss,
        gcs_loss_timeout_s=args.gcs_loss_timeout,
        offboard_loss_action=args.offboard_loss,
        offboard_loss_timeout_s=args.offboard_loss_timeout,
        geofence_radius=args.geofence_radius,
        geofence_altitude=args.geofence_altitude,
        geofence_action=args.geofence_action,
        duration=args.duration,
        signing_key=_signing_key(args.signing_key_file),
    )
    return run_main(settings)


def _signing_key(path: Path | None) -> bytes | None:
    if path is None:
        return None
    try:
        return read_key(path)
    except (OSError, ValueError) as error:
        raise SystemExit(f"pantomime sim: signing key: {error}") from None


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m sim", description=__doc__.splitlines()[0])
    configure(parser)
    return run(parser.parse_args(argv))
