"""``pantomime router``: a Zenoh router that lets in only who may fly, or its zenohd config.

Over several hosts, trackers, the service (or two) and dashboards connect as clients to one
router. That router holds the users file and the access policy
(:class:`contract.session.AccessPolicy`). Two ways to run it, with the same policy:

* the upstream router, ``zenohd`` (built with ``cargo install zenohd --locked``, or the
  ``eclipse/zenoh`` image): ``pantomime router --zenohd-config router.json5 ...`` writes its
  config and exits; then ``zenohd -c router.json5``;
* a Python session in router mode (zenoh-python routes between client sessions, no binary
  needed): ``pantomime router ...`` runs it until SIGINT or SIGTERM.

``pantomime router --new-users pantomime,tracker,operator --users-file users.txt`` writes a
users file with random passwords (mode 0600) to start from.

Each tracker login is granted its own people (``--trackers LOGIN=USER,USER``, repeated per
login; ``lab-*`` grants every user id starting ``lab-``, ``*`` every user), each service
login the people it serves (``--services LOGIN=USER,...``; a bare ``--services LOGIN``
serves everyone).

Examples::

    pantomime router --new-users pantomime,alice-cam,bob-cam --users-file users.txt
    pantomime router --listen tcp/0.0.0.0:7447 --users-file users.txt \\
        --services pantomime --trackers alice-cam=alice --trackers bob-cam=bob
    pantomime router ... --zenohd-config router.json5 && zenohd -c router.json5
"""

from __future__ import annotations

import argparse
import json
import os
import secrets
import signal
import sys
import threading
from pathlib import Path

from contract.session import AccessPolicy, config_dict, make_config, nested


def new_users(path: Path, users: list[str]) -> None:
    """Write ``user:password`` lines with fresh random passwords; refuse to overwrite."""
    lines = [f"{user}:{secrets.token_urlsafe(18)}\n" for user in users]
    descriptor = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
    with os.fdopen(descriptor, "w") as handle:
        handle.writelines(lines)


def zenohd_config(
    listen: list[str], policy: AccessPolicy, users_file_there: str | None = None
) -> dict:
    """The upstream router's config file for ``listen`` and ``policy`` (JSON, valid JSON5);
    ``users_file_there``: where zenohd will find the users file (e.g. inside its container)."""
    values = config_dict("router", listen, policy=policy)
    if users_file_there is not None:
        values["transport/auth/usrpwd/dictionary_file"] = users_file_there
    return nested(values)


def _names(text: str | None) -> list[str]:
    return [n.strip() for n in (text or "").split(",") if n.strip()]


EXAMPLE = "pantomime router --new-users pantomime,tracker --users-file users.txt"


def parse_grants(values: list[str] | None, what: str) -> dict[str, list[str]] | list[str]:
    """``["cam1=alice,bob", "cam2=lab-*"]`` -> ``{"cam1": ["alice", "bob"], "cam2":
    ["lab-*"]}``. Values without ``=`` are bare logins (``["a,b"]`` -> ``["a", "b"]``), which
    :class:`~contract.session.AccessPolicy` grants every user for services and refuses for
    trackers."""
    grants: dict[str, list[str]] = {}
    bare: list[str] = []
    for value in values or []:
        login, equals, users = value.partition("=")
        if equals:
            grants.setdefault(login.strip(), []).extend(_names(users))
        else:
            bare.extend(_names(value))
    if not bare:
        return grants
    if grants:
        if what == "trackers":
            raise ValueError(f"say which users tracker {bare[0]!r} may publish: {bare[0]}=USER,...")
        grants.update({login: ["*"] for login in bare})
        return grants
    return bare


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--listen", action="append", help="endpoint, e.g. tcp/0.0.0.0:7447 (default loopback)"
    )
    parser.add_argument("--users-file", required=True, help="user:password lines (Zenoh's)")
    parser.add_argument(
        "--services",
        action="append",
        help="LOGIN=USER,... a service login and the people it serves (bare LOGIN: everyone); "
        "repeat per login",
    )
    parser.add_argument(
        "--trackers",
        action="append",
        help="LOGIN=USER,... a tracker login and the people it may publish (USER may be "
        "'prefix*' or '*'); repeat per login",
    )
    parser.add_argument(
        "--stop", help="comma-separated users that may stop (default: every authenticated user)"
    )
    parser.add_argument("--zenohd-config", help="write zenohd's config here and exit")
    parser.add_argument(
        "--zenohd-users-file", help="the users file's path as zenohd sees it (default: this one)"
    )
    parser.add_argument("--new-users", help="write --users-file with these users and exit")


def run(args: argparse.Namespace) -> int:
    users_file = Path(args.users_file)
    try:
        if args.new_users:
            new_users(users_file, _names(args.new_users))
            print(f"wrote {users_file} (mode 0600): {', '.join(_names(args.new_users))}")
            return 0
        listen = args.listen or ["tcp/127.0.0.1:7447"]
        stop = tuple(_names(args.stop)) if args.stop is not None else None
        policy = AccessPolicy(
            users_file,
            parse_grants(args.services, "services"),
            parse_grants(args.trackers, "trackers"),
            stop,
        )
        if args.zenohd_config:
            text = json.dumps(zenohd_config(listen, policy, args.zenohd_users_file), indent=2)
            header = "// zenohd's config, written by `pantomime router --zenohd-config`: edit the\n"
            header += "// policy there (contract/session.py), not here.\n"
            Path(args.zenohd_config).write_text(header + text + "\n")
            print(f"wrote {args.zenohd_config}: zenohd -c {args.zenohd_config}")
            return 0
        config = make_config("router", listen, policy=policy)
    except (OSError, ValueError) as error:
        print(f"pantomime router: {error}", file=sys.stderr)
        return 2
    import zenoh

    stop_event = threading.Event()
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stop_event.set())
    try:
        session = zenoh.open(config)
    except zenoh.ZError as error:
        print(f"pantomime router: cannot listen on {', '.join(listen)}: {error}", file=sys.stderr)
        return 2
    with session:
        print(f"pantomime router: listening on {', '.join(listen)}", flush=True)
        stop_event.wait()
    return 0
