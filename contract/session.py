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
  with wrong, credentials is refused before any message is read. Then each login is granted
  **its own people**: every tracker and every service login comes with the pantomime users
  it may publish or serve, as patterns (``alice``; ``lab-*``, every user whose id starts with
  ``lab-``; ``*``, every user). By key:

  ==============================  ==============================================================
  ``pantomime/<u>/joints``,       put: the trackers granted ``<u>`` only; subscribe: the
  ``pantomime/<u>/view``          services granted ``<u>`` only (people's poses and camera
                                  images are nobody else's business)
  ``pantomime/<u>/behaviour``     put, answer queries (reply): the services granted ``<u>``
                                  only; subscribe and query: every authenticated user
  ``pantomime/control/stop``      put: every authenticated user (``stop=None``, the default), or
                                  only the users named in ``stop``; subscribe: ``services``
  anything else                   denied (``default_permission = "deny"``: the admin space too)
  ==============================  ==============================================================

  So a tracker's credentials fly only its own people's drone (issue 19: tracker ``bob`` on
  ``pantomime/alice/joints`` made a take-off "from alice" and the vehicle climbed), put only
  their camera views (bob's JPEG on ``pantomime/alice/view`` was served as alice's), and a
  service login used from another host reads and speaks for only the users its service
  serves: give each service host its own login. Zenoh enforces it where each message enters
  (``ingress``) or leaves (``egress``) the listening session: a service may declare its
  wildcard subscriber and queryable, but only its users' samples are routed to it and only
  its users' replies and behaviours leave it; a tracker sees the wildcard subscriber (so its
  publisher knows someone listens) but may put only on its users' keys. The same config
  runs the Python router and ``zenohd`` (:func:`config_dict`).

  Zenoh's users file has room for nothing but ``user:password`` (``zenohd`` reads it as it
  is), so which users each login may publish is the policy's (``--trackers
  cam1=alice,bob``; ``zenoh_trackers = {cam1 = ["alice", "bob"]}`` in the service's
  settings); :meth:`AccessPolicy.owner` tells the service which tracker a user belongs to,
  for its per-tracker admission quota (:mod:`service.hub`).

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
import re
from collections.abc import Mapping, Sequence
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


USER_GRANT = re.compile(r"[A-Za-z0-9_-]{0,64}\*?")
"""A grant of pantomime users: an id, a prefix then ``*``, or ``*`` (every user)."""

Grants = Mapping[str, Sequence[str]]
"""Login -> the user patterns it is granted (:data:`USER_GRANT`)."""


def _grants(value: Grants | Sequence[str], what: str, bare: tuple[str, ...] | None) -> dict:
    """``value`` as ``{login: (pattern, ...)}``; a bare login (a sequence of names) gets
    ``bare``, or is an error when ``bare`` is None."""
    if not isinstance(value, Mapping):
        if bare is None:
            raise ValueError(
                f"say which users each of the {what} may publish ({what} = {{login = "
                f'["alice"]}}, --{what} login=alice,bob, or "*" for every user)'
            )
        value = {login: bare for login in value}
    grants: dict[str, tuple[str, ...]] = {}
    for login, patterns in value.items():
        patterns = (patterns,) if isinstance(patterns, str) else tuple(patterns)
        if not patterns:
            raise ValueError(f"{what} login {login!r} is granted no users")
        for pattern in patterns:
            if not isinstance(pattern, str) or not pattern or not USER_GRANT.fullmatch(pattern):
                raise ValueError(
                    f"{what} login {login!r}: {str(pattern)[:70]!r} is not a user id, a "
                    "prefix followed by '*', or '*'"
                )
            if pattern == "control":
                raise ValueError(f"{what} login {login!r}: 'control' is not a user")
        grants[login] = patterns
    return grants


def grant_keys(patterns: Sequence[str], suffix: str) -> list[str]:
    """The key expressions ``pantomime/<pattern>/<suffix>`` for user patterns (``lab-*``
    becomes Zenoh's chunk wildcard ``lab-$*``).

    >>> grant_keys(["alice", "lab-*", "*"], "joints")
    ['pantomime/alice/joints', 'pantomime/lab-$*/joints', 'pantomime/*/joints']
    """
    chunks = [p if not p.endswith("*") or p == "*" else p[:-1] + "$*" for p in patterns]
    return [f"{keys.PREFIX}/{chunk}/{suffix}" for chunk in chunks]


def grants_user(patterns: Sequence[str], user: str) -> bool:
    """Whether ``patterns`` grant ``user``."""
    return any(p == user or (p.endswith("*") and user.startswith(p[:-1])) for p in patterns)


@dataclass(frozen=True)
class AccessPolicy:
    """Who may connect to a listening session and what each may do (module docstring).

    Parameters
    ----------
    users_file : path
        Zenoh's dictionary file: one ``user:password`` per line; only these may connect.
    services : mapping of login to user patterns, or sequence of logins
        The logins of pantomime services and the users each serves (a bare login: every
        user, ``*``). Give each service host its own login.
    trackers : mapping of login to user patterns
        The logins that may publish joint frames and views, each for its own users only.
    stop : sequence of str, optional
        Users that may put on the stop key; None (the default): every authenticated user.
    """

    users_file: Path
    services: Grants | Sequence[str]
    trackers: Grants | Sequence[str]  # a bare sequence is refused: say whose joints
    stop: tuple[str, ...] | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "users_file", Path(self.users_file))
        object.__setattr__(self, "services", _grants(self.services, "services", ("*",)))
        trackers = _grants(self.trackers, "trackers", None) if self.trackers else {}
        object.__setattr__(self, "trackers", trackers)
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

    def owner(self, user: str) -> str:
        """The tracker login(s) that may publish ``user``, by the most specific grant (an
        exact id, then the longest prefix, then ``*``); ``""`` if none may."""
        return owner_of(self.trackers, user)  # type: ignore[arg-type]

    def access_control(self) -> dict[str, Any]:
        """Zenoh's ``access_control`` section for this policy (the table above)."""
        behaviours, stop = keys.ALL_BEHAVIOURS, keys.STOP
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
        # Declaring a wildcard subscriber or queryable is allowed to every service (so a
        # tracker's publisher sees someone listening); the samples, replies and behaviours
        # that pass are each login's own users' (a rule on a wildcard key admits a
        # declaration only if the rule's keys include the whole of it).
        services: Grants = self.services  # type: ignore[assignment]
        trackers: Grants = self.trackers  # type: ignore[assignment]  # made a mapping above
        for login, patterns in services.items():
            allow(
                f"service-{login}",
                (login,),
                [
                    ("ingress", ["declare_subscriber"], [keys.ALL_JOINTS, keys.ALL_VIEWS, stop]),
                    ("ingress", ["declare_queryable"], [behaviours]),
                    ("ingress", ["put", "reply"], grant_keys(patterns, "behaviour")),
                    (
                        "egress",
                        ["put"],
                        [*grant_keys(patterns, "joints"), *grant_keys(patterns, "view"), stop],
                    ),
                    ("egress", ["query"], [behaviours]),
                ],
            )
        for login, patterns in trackers.items():
            allow(
                f"tracker-{login}",
                (login,),
                [
                    (
                        "ingress",
                        ["put"],
                        [*grant_keys(patterns, "joints"), *grant_keys(patterns, "view")],
                    ),
                    ("egress", ["declare_subscriber"], [keys.ALL_JOINTS, keys.ALL_VIEWS]),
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


def owner_of(trackers: Grants, user: str) -> str:
    """The tracker login(s) (comma-joined, sorted) whose most specific grant names ``user``:
    an exact id beats the longest prefix, which beats ``*``; ``""`` if none does.

    >>> owner_of({"cam1": ["alice"], "lab": ["lab-*"], "any": ["*"]}, "lab-3")
    'lab'
    """
    best: tuple[int, list[str]] = (-1, [])
    for login, patterns in trackers.items():
        for pattern in patterns:
            if pattern == user:
                rank = 1000
            elif grants_user([pattern], user):
                rank = len(pattern) - 1
            else:
                continue
            if rank > best[0]:
                best = (rank, [login])
            elif rank == best[0] and login not in best[1]:
                best[1].append(login)
    return ",".join(sorted(best[1]))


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
