"""How a pantomime process configures its Zenoh session: every tracker, router and the service.

Explicit endpoints, multicast scouting off (the default scouts out of the real interface)
and no listening unless asked (a Zenoh peer listens on every interface by default),
following zenoh-python's examples: the config is set by path. ``zenoh`` is imported when a
config is made, so the rest of the contract stays importable without it.

**Who may fly.** Zenoh's own user/password authentication and access control (ACL), in two
parts:

* :class:`Credentials`: who this session is. Sent when it connects to a router or peer that
  asks (Zenoh's ``transport/auth/usrpwd``: a challenge and response, the password itself
  never crosses the wire).
* :class:`AccessPolicy`: who may connect to a session that *listens* (the service in peer
  mode, or the router) and what each may do. Everyone who connects must be in
  ``users_file`` (``user:password`` lines, Zenoh's dictionary file); a session without, or
  with wrong, credentials is refused before any message is read. Then, by key:

  ==============================  ==============================================================
  ``pantomime/*/joints``,         put: ``trackers`` only; subscribe: ``services`` only (people's
  ``pantomime/*/view``            poses and camera images are nobody else's business)
  ``pantomime/*/behaviour``       put, answer queries (a queryable): ``services`` only; subscribe
                                  and query: every authenticated user
  ``pantomime/control/stop``      put: every authenticated user (``stop=None``, the default), or
                                  only the users named in ``stop``; subscribe: ``services``
  anything else                   denied (``default_permission = "deny"``: the admin space too)
  ==============================  ==============================================================

  The stop is open to every authenticated user by default because it only ever makes the
  vehicle safer: it brakes and holds, and it never cancels a land (the drone adapter's
  order, ``service/intent_order.py``); a person next to a tracker must not need the
  operator's REST token to stop a drone flying at them. Its cost: any credential holder can
  keep gesture control switched off (each stop latches it off). ``stop=(...)`` narrows it
  to a named group (e.g. operators and the trackers).

Listening on anything but loopback without an :class:`AccessPolicy` is refused
(:func:`check_listen`): on a network, a Zenoh session that any host can join lets any host
fly the drone.

TLS (``tls/`` endpoints) encrypts the link and can authenticate by certificate; user and
password were chosen as the default because they need no PKI, work the same in the Python
router and in ``zenohd``, and are tested here end to end. Usernames and passwords travel
inside the session handshake, not in the clear, but the data afterwards is not encrypted:
on a network you do not trust, use ``tls/`` endpoints as well (Zenoh's
``transport/link/tls`` settings; not wired into pantomime's settings yet).
"""

from __future__ import annotations

import ipaddress
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from . import keys

if TYPE_CHECKING:
    import zenoh

MIN_PASSWORD = 8


@dataclass(frozen=True)
class Credentials:
    """The user and password this session authenticates with (never shown in ``repr``)."""

    user: str
    password: str = field(repr=False)

    def __post_init__(self) -> None:
        if not self.user or ":" in self.user or any(c.isspace() for c in self.user):
            raise ValueError(f"Zenoh user {self.user!r} must be non-empty, without ':' or spaces")
        if len(self.password) < MIN_PASSWORD:
            raise ValueError(
                f"Zenoh password for {self.user!r} must have at least {MIN_PASSWORD} characters"
            )


PASSWORD_ENV = "PANTOMIME_ZENOH_PASSWORD"


def credentials_for(
    user: str | None, password_file: str | Path | None = None, environ: dict | None = None
) -> Credentials | None:
    """A tracker's credentials: ``user`` and a password read from ``password_file`` (its first
    line) or else the ``PANTOMIME_ZENOH_PASSWORD`` environment variable; never from the
    command line, where every user of the machine can read it. None without a user.
    """
    import os

    if user is None:
        return None
    if password_file is not None:
        lines = Path(password_file).read_text().splitlines()
        password = lines[0] if lines else ""
    else:
        password = (os.environ if environ is None else environ).get(PASSWORD_ENV, "")
        if not password:
            raise ValueError(f"Zenoh user {user!r} needs a password: {PASSWORD_ENV} or a file")
    return Credentials(user, password)


def read_users(path: str | Path) -> dict[str, str]:
    """The ``user:password`` lines of a Zenoh dictionary file (ValueError if malformed)."""
    users: dict[str, str] = {}
    for number, line in enumerate(Path(path).read_text().splitlines(), 1):
        if not line.strip():
            continue
        user, colon, password = line.partition(":")
        if not colon:
            raise ValueError(f"{path}:{number}: expected user:password")
        Credentials(user, password)  # the same rules as for a session's own credentials
        users[user] = password
    if not users:
        raise ValueError(f"{path}: no users")
    return users


@dataclass(frozen=True)
class AccessPolicy:
    """Who may connect to a listening session and what each may do (module docstring).

    Parameters
    ----------
    users_file : path
        Zenoh's dictionary file: one ``user:password`` per line; only these may connect.
    services : sequence of str
        Users that are a pantomime service (or a second instance of it).
    trackers : sequence of str
        Users that may publish joint frames.
    stop : sequence of str, optional
        Users that may put on the stop key; None (the default): every authenticated user.
    """

    users_file: Path
    services: tuple[str, ...]
    trackers: tuple[str, ...]
    stop: tuple[str, ...] | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "users_file", Path(self.users_file))
        object.__setattr__(self, "services", tuple(self.services))
        object.__setattr__(self, "trackers", tuple(self.trackers))
        if self.stop is not None:
            object.__setattr__(self, "stop", tuple(self.stop))
        try:
            known = read_users(self.users_file)
        except OSError as error:
            raise ValueError(f"Zenoh users file: {error}") from None
        named = {*self.services, *self.trackers, *(self.stop or ())}
        unknown = sorted(named - set(known))
        if unknown:
            raise ValueError(f"{self.users_file} has no user {', '.join(map(repr, unknown))}")
        if self.stop == ():
            raise ValueError("nobody could stop the drone over Zenoh: name at least one user")
        if not self.services:
            raise ValueError("name the service's users: only they may publish behaviours")

    def access_control(self) -> dict[str, Any]:
        """Zenoh's ``access_control`` section for this policy (the table above)."""
        joints, behaviours, stop = keys.ALL_JOINTS, keys.ALL_BEHAVIOURS, keys.STOP
        views = keys.ALL_VIEWS  # a tracker's annotated camera frames, for the console
        rules: list[dict[str, Any]] = []
        subjects: list[dict[str, Any]] = [{"id": "everyone"}]  # every authenticated session
        policies: list[dict[str, Any]] = []

        def allow(subject: str, usernames: tuple[str, ...] | None, grants: list) -> None:
            if usernames is not None:
                subjects.append({"id": subject, "usernames": list(usernames)})
            ids = []
            for flow, messages, key_exprs in grants:
                ids.append(f"{subject}-{len(rules)}")
                rules.append(
                    {
                        "id": ids[-1],
                        "permission": "allow",
                        "flows": [flow],
                        "messages": messages,
                        "key_exprs": key_exprs,
                    }
                )
            policies.append({"subjects": [subject], "rules": ids})

        # Ingress: what a remote session may send here; egress: what it may be sent.
        allow(
            "services",
            self.services,
            [
                ("ingress", ["put", "declare_queryable", "reply"], [behaviours]),
                ("ingress", ["declare_subscriber"], [joints, views, stop]),
                ("egress", ["put"], [joints, views, stop]),
                ("egress", ["query"], [behaviours]),
            ],
        )
        if self.trackers:  # the egress rule lets a tracker see the service listening
            allow(
                "trackers",
                self.trackers,
                [
                    ("ingress", ["put"], [joints, views]),
                    ("egress", ["declare_subscriber"], [joints, views]),
                ],
            )
        allow(
            "everyone",
            None,
            [
                ("ingress", ["query", "declare_subscriber"], [behaviours]),
                ("egress", ["put", "reply", "declare_queryable"], [behaviours]),
            ],
        )
        allow("stoppers" if self.stop else "everyone", self.stop, [("ingress", ["put"], [stop])])
        return {
            "enabled": True,
            "default_permission": "deny",
            "rules": rules,
            "subjects": subjects,
            "policies": policies,
        }


def is_loopback(endpoint: str) -> bool:
    """True if a Zenoh endpoint (``tcp/127.0.0.1:7447``, ``udp/[::1]:7447``) is this host only."""
    _, _, address = endpoint.partition("/")
    address = address.split("#", 1)[0].split("?", 1)[0]
    if endpoint.startswith("unixsock-stream/"):
        return True
    host = address.rsplit(":", 1)[0].strip("[]")
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:  # a host name, an interface: not provably this host
        return False


def check_listen(listen: list[str] | None, policy: AccessPolicy | None) -> None:
    """ValueError if a session would listen beyond loopback without an access policy."""
    exposed = [e for e in listen or () if not is_loopback(e)]
    if exposed and policy is None:
        raise ValueError(
            f"refusing to listen on {', '.join(exposed)} without Zenoh credentials: anyone who "
            "can reach it could publish joints and fly the drone. Give a users file and the "
            "tracker and service users (docs/service.md, 'Who may fly'), or listen on "
            "tcp/127.0.0.1 only."
        )


def config_dict(
    mode: str = "peer",
    listen: list[str] | None = None,
    connect: list[str] | None = None,
    credentials: Credentials | None = None,
    policy: AccessPolicy | None = None,
) -> dict[str, Any]:
    """The session's settings as ``{path: value}`` (also what ``zenohd`` is given)."""
    if mode not in ("peer", "client", "router"):
        raise ValueError(f"Zenoh mode must be peer, client or router, got {mode!r}")
    check_listen(listen, policy)
    values: dict[str, Any] = {
        "mode": mode,
        "scouting/multicast/enabled": False,
        "listen/endpoints": list(listen or []),
    }
    if connect:
        values["connect/endpoints"] = list(connect)
    if credentials is not None:
        values["transport/auth/usrpwd/user"] = credentials.user
        values["transport/auth/usrpwd/password"] = credentials.password
    if policy is not None:
        values["transport/auth/usrpwd/dictionary_file"] = str(policy.users_file.resolve())
        values["access_control"] = policy.access_control()
    return values


def make_config(
    mode: str = "peer",
    listen: list[str] | None = None,
    connect: list[str] | None = None,
    credentials: Credentials | None = None,
    policy: AccessPolicy | None = None,
) -> zenoh.Config:
    """A Zenoh config with explicit endpoints, multicast scouting off, and optionally this
    session's credentials and, for a listening session, who may connect and do what.

    Raises
    ------
    ValueError
        Listening beyond loopback without a policy, or a bad mode.
    """
    import zenoh

    config = zenoh.Config()
    for path, value in config_dict(mode, listen, connect, credentials, policy).items():
        config.insert_json5(path, json.dumps(value))
    return config


def nested(values: dict[str, Any]) -> dict[str, Any]:
    """``{"a/b": 1}`` -> ``{"a": {"b": 1}}``: a :func:`config_dict` as a Zenoh config file."""
    tree: dict[str, Any] = {}
    for path, value in values.items():
        *parents, leaf = path.split("/")
        node = tree
        for part in parents:
            node = node.setdefault(part, {})
        node[leaf] = value
    return tree
