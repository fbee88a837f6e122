"""Who may fly: Zenoh authentication and access control, with real sessions on loopback.

A router (a Python session in router mode, as in a deployment over several hosts) holds the
users file and the ACL; the service, trackers and others connect to it as clients. Each
negative ("X never arrives") is checked at a point where it would have arrived: Zenoh keeps
each link's messages in order, and a router routes one link's messages in order, so once a
later message or a query's reply has come through, the earlier one would have too.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Iterator
from contextlib import ExitStack, contextmanager
from dataclasses import dataclass, field

import pytest

zenoh = pytest.importorskip("zenoh")

from contract import keys  # noqa: E402
from contract.session import (  # noqa: E402
    AccessPolicy,
    Credentials,
    check_listen,
    is_loopback,
    make_config,
    read_users,
)
from service.testing import loopback_endpoint, poll_until  # noqa: E402

PASSWORDS = {
    "svc": "service-secret",
    "cam": "tracker-secret",
    "op": "operator-secret",
    "bob-cam": "bobs-tracker-secret",
    "svc-b": "service-b-secret",
}
JOINTS = keys.joints("alice")
TRACKERS = {"cam": ["alice"], "bob-cam": ["bob"]}  # each tracker login its own people
BEHAVIOUR = keys.behaviour("alice")


@pytest.fixture
def users_file(tmp_path):
    path = tmp_path / "users.txt"
    path.write_text("".join(f"{u}:{p}\n" for u, p in PASSWORDS.items()))
    return path


def creds(user: str, password: str | None = None) -> Credentials:
    return Credentials(user, password or PASSWORDS[user])


@dataclass
class Heard:
    """What a session's subscribers received, by key."""

    lock: threading.Lock = field(default_factory=threading.Lock)
    samples: dict[str, list[bytes]] = field(default_factory=dict)

    def __call__(self, sample) -> None:
        with self.lock:
            self.samples.setdefault(str(sample.key_expr), []).append(sample.payload.to_bytes())

    def of(self, key: str) -> list[bytes]:
        with self.lock:
            return list(self.samples.get(key, []))


@contextmanager
def network(policy: AccessPolicy) -> Iterator[tuple[str, zenoh.Session, Heard]]:
    """A router enforcing ``policy`` and the service connected to it as ``svc``: the service
    hears joints and stops, answers behaviour queries with b"real"."""
    endpoint = loopback_endpoint()
    heard = Heard()
    with ExitStack() as stack:
        stack.enter_context(zenoh.open(make_config("router", [endpoint], policy=policy)))
        service = stack.enter_context(
            zenoh.open(make_config("client", connect=[endpoint], credentials=creds("svc")))
        )
        stack.enter_context(service.declare_subscriber(keys.ALL_JOINTS, heard))
        stack.enter_context(service.declare_subscriber(keys.STOP, heard))
        stack.enter_context(
            service.declare_queryable(keys.ALL_BEHAVIOURS, lambda q: q.reply(BEHAVIOUR, b"real"))
        )
        yield endpoint, service, heard


def client(endpoint: str, credentials: Credentials | None) -> zenoh.Session:
    return zenoh.open(make_config("client", connect=[endpoint], credentials=credentials))


def answers(session: zenoh.Session, key: str = BEHAVIOUR) -> list[bytes]:
    """A query's replies; it also marks everything this session sent before as delivered."""
    return [r.ok.payload.to_bytes() for r in session.get(key, timeout=5.0) if r.ok is not None]


def test_a_session_without_or_with_wrong_credentials_is_refused(users_file) -> None:
    policy = AccessPolicy(users_file, services=["svc"], trackers=TRACKERS)
    with network(policy) as (endpoint, _, heard):
        for credentials in (None, Credentials("cam", "not-the-password"), creds("nobody", "x" * 9)):
            with pytest.raises(zenoh.ZError):
                client(endpoint, credentials)
        # A peer does not fail to open, it keeps trying: it is connected to nobody.
        config = make_config("peer", connect=[endpoint])
        with zenoh.open(config) as stranger:
            stranger.put(JOINTS, b"from a stranger")
            assert stranger.info.routers_zid() == [] and stranger.info.peers_zid() == []
        with client(endpoint, creds("cam")) as tracker:
            tracker.put(JOINTS, b"from the tracker")
            assert poll_until(lambda: heard.of(JOINTS) == [b"from the tracker"], 5)


def test_only_trackers_publish_joints_and_only_the_service_reads_them(users_file) -> None:
    policy = AccessPolicy(users_file, services=["svc"], trackers=TRACKERS)
    with network(policy) as (endpoint, _, heard):
        with client(endpoint, creds("op")) as operator, client(endpoint, creds("cam")) as tracker:
            spied = Heard()
            spy = operator.declare_subscriber(keys.ALL_JOINTS, spied)
            operator.put(JOINTS, b"forged by the operator")
            assert answers(operator) == [b"real"]  # the forged frame was seen (and refused) first
            publisher = tracker.declare_publisher(JOINTS)
            assert poll_until(lambda: publisher.matching_status.matching, 5)  # the tracker's wait
            publisher.put(b"from the tracker")
            assert answers(tracker) == [b"real"]  # the tracker may query behaviours
            assert poll_until(lambda: heard.of(JOINTS) == [b"from the tracker"], 5)
            assert answers(operator) == [b"real"]  # a frame routed to the spy came before this
            assert spied.of(JOINTS) == [b"forged by the operator"]  # its own put, locally only
            spy.undeclare()
            publisher.undeclare()


def test_only_the_service_publishes_and_answers_for_behaviours(users_file) -> None:
    policy = AccessPolicy(users_file, services=["svc"], trackers=TRACKERS)
    with network(policy) as (endpoint, service, _):
        with client(endpoint, creds("op")) as forger, client(endpoint, creds("cam")) as reader:
            seen = Heard()
            subscriber = reader.declare_subscriber(keys.ALL_BEHAVIOURS, seen)
            assert poll_until(lambda: answers(reader) == [b"real"], 5)  # the service answers
            forger.put(BEHAVIOUR, b"forged behaviour")
            # A round trip after the put: it has reached the router. (Asked before the forged
            # queryable exists: a session may answer its own query locally, no round trip.)
            assert answers(forger) == [b"real"]
            service.put(BEHAVIOUR, b"from the service")
            assert poll_until(lambda: seen.of(BEHAVIOUR) == [b"from the service"], 5)
            fake = forger.declare_queryable(
                keys.ALL_BEHAVIOURS, lambda q: q.reply(BEHAVIOUR, b"forged answer")
            )
            for _ in range(3):  # never the forged queryable's answer, however long it is up
                assert answers(reader) == [b"real"]
                time.sleep(0.2)
            fake.undeclare()
            subscriber.undeclare()


@pytest.mark.parametrize(
    ("stop", "may_stop"),
    [(None, {"op", "cam"}), (["op"], {"op"})],
    ids=["everyone authenticated", "a named group"],
)
def test_the_stop_is_open_to_the_chosen_group(users_file, stop, may_stop) -> None:
    policy = AccessPolicy(users_file, services=["svc"], trackers=TRACKERS, stop=stop)
    with network(policy) as (endpoint, _, heard):
        for user in ("cam", "op"):
            with client(endpoint, creds(user)) as session:
                session.put(keys.STOP, user.encode())
                assert answers(session) == [b"real"]  # the stop reached the router before this
        assert poll_until(lambda: len(heard.of(keys.STOP)) == len(may_stop), 5)
        assert answers(client(endpoint, creds("op"))) == [b"real"]
        assert {p.decode() for p in heard.of(keys.STOP)} == may_stop


def test_a_listening_service_enforces_the_policy_itself(users_file) -> None:
    """No router: the service listens (peer mode) and trackers connect to it directly."""
    endpoint = loopback_endpoint()
    policy = AccessPolicy(users_file, services=["svc"], trackers=TRACKERS)
    heard = Heard()
    config = make_config("peer", [endpoint], credentials=creds("svc"), policy=policy)
    with zenoh.open(config) as service, service.declare_subscriber(keys.ALL_JOINTS, heard):
        with service.declare_queryable(keys.ALL_BEHAVIOURS, lambda q: q.reply(BEHAVIOUR, b"ok")):
            with pytest.raises(zenoh.ZError):
                client(endpoint, None)
            with client(endpoint, creds("op")) as operator:
                operator.put(JOINTS, b"forged")
                assert answers(operator) == [b"ok"]
            with client(endpoint, creds("cam")) as tracker:
                tracker.put(JOINTS, b"real")
                assert poll_until(lambda: heard.of(JOINTS) == [b"real"], 5)


def test_listening_beyond_loopback_needs_a_policy(users_file) -> None:
    for endpoint in ("tcp/0.0.0.0:7447", "tcp/[::]:7447", "tcp/192.0.2.1:7447", "tcp/host:7447"):
        assert not is_loopback(endpoint)
        with pytest.raises(ValueError, match="without Zenoh credentials"):
            make_config("peer", [endpoint])
        check_listen([endpoint], AccessPolicy(users_file, services=["svc"], trackers=TRACKERS))
    for endpoint in ("tcp/127.0.0.1:7447", "tcp/[::1]:7447", "tcp/localhost:7447",
                     "udp/127.0.0.2:7447#iface=lo"):  # fmt: skip
        assert is_loopback(endpoint)
        check_listen([endpoint], None)


def test_policies_and_credentials_are_checked(users_file, tmp_path) -> None:
    with pytest.raises(ValueError, match="no user 'nobody'"):
        AccessPolicy(users_file, services=["svc"], trackers={"nobody": ["alice"]})
    with pytest.raises(ValueError, match="say which users"):
        AccessPolicy(users_file, services=["svc"], trackers=["cam"])  # a bare tracker login
    with pytest.raises(ValueError, match="is not a user id"):
        AccessPolicy(users_file, services=["svc"], trackers={"cam": ["al*ce"]})
    with pytest.raises(ValueError, match="nobody could stop"):
        AccessPolicy(users_file, services=["svc"], trackers=TRACKERS, stop=[])
    with pytest.raises(ValueError, match="at least 8"):
        Credentials("cam", "short")
    bad = tmp_path / "bad.txt"
    bad.write_text("just-a-name\n")
    with pytest.raises(ValueError, match="expected user:password"):
        read_users(bad)
    assert "tracker-secret" not in repr(creds("cam"))
    with pytest.raises(ValueError, match="users file"):
        AccessPolicy(tmp_path / "missing.txt", services=["svc"], trackers=TRACKERS)


# -- issue 19: each login bound to its own people ------------------------------------------


def test_a_tracker_publishes_only_its_own_users_joints_and_views(users_file) -> None:
    """Findings 1 and 8: tracker ``bob-cam`` on ``pantomime/alice/joints`` flew alice's drone
    (a take-off "from alice"), and his JPEG on ``pantomime/alice/view`` was served as hers."""
    policy = AccessPolicy(users_file, services=["svc"], trackers=TRACKERS)
    with network(policy) as (endpoint, service, heard):
        stack = ExitStack()
        with stack:
            stack.enter_context(service.declare_subscriber(keys.ALL_VIEWS, heard))
            bob = stack.enter_context(client(endpoint, creds("bob-cam")))
            alice = stack.enter_context(client(endpoint, creds("cam")))
            forged = bob.declare_publisher(JOINTS)
            assert poll_until(lambda: forged.matching_status.matching, 5)  # it sees a listener
            forged.put(b"bob as alice")
            bob.put(keys.view("alice"), b"\xff\xd8\xff bob's picture")
            bob.put(keys.joints("bob"), b"bob as bob")
            assert answers(bob) == [b"real"]  # everything bob put has reached the router
            alice.put(JOINTS, b"alice")
            alice.put(keys.view("alice"), b"\xff\xd8\xff alice's picture")
            assert poll_until(lambda: heard.of(keys.view("alice")), 5)
            assert heard.of(JOINTS) == [b"alice"]
            assert heard.of(keys.view("alice")) == [b"\xff\xd8\xff alice's picture"]
            assert heard.of(keys.joints("bob")) == [b"bob as bob"]
            forged.undeclare()


def test_a_tracker_granted_a_prefix_publishes_every_user_under_it_only(users_file) -> None:
    policy = AccessPolicy(users_file, services=["svc"], trackers={"cam": ["lab-*"]})
    with network(policy) as (endpoint, _, heard):
        with client(endpoint, creds("cam")) as tracker:
            for user in ("lab-1", "lab-22", "alice", "la"):
                tracker.put(keys.joints(user), user.encode())
            assert answers(tracker) == [b"real"]
            assert poll_until(lambda: heard.of(keys.joints("lab-22")), 5)
            assert set(heard.samples) == {keys.joints("lab-1"), keys.joints("lab-22")}
    assert policy.owner("lab-7") == "cam" and policy.owner("alice") == ""


def test_a_service_login_reads_and_speaks_for_its_own_users_only(users_file) -> None:
    """Finding 9: one secret for every service: a service login used from another host read
    every joint frame, published behaviours others received and answered the query."""
    policy = AccessPolicy(
        users_file, services={"svc": ["alice"], "svc-b": ["bob"]}, trackers=TRACKERS
    )
    with network(policy) as (endpoint, _, heard):
        with ExitStack() as stack:
            thief = stack.enter_context(client(endpoint, creds("svc-b")))
            stolen = Heard()
            stack.enter_context(thief.declare_subscriber(keys.ALL_JOINTS, stolen))
            forge = lambda q: q.reply(BEHAVIOUR, b"forged")  # noqa: E731
            stack.enter_context(thief.declare_queryable(keys.ALL_BEHAVIOURS, forge))
            reader = stack.enter_context(client(endpoint, creds("op")))
            seen = Heard()
            stack.enter_context(reader.declare_subscriber(keys.ALL_BEHAVIOURS, seen))
            alice = stack.enter_context(client(endpoint, creds("cam")))
            bob = stack.enter_context(client(endpoint, creds("bob-cam")))
            time.sleep(0.5)  # the declarations reach the router
            alice.put(JOINTS, b"alice's pose")
            bob.put(keys.joints("bob"), b"bob's pose")
            thief.put(BEHAVIOUR, b"forged behaviour")
            thief.put(keys.behaviour("bob"), b"bob's behaviour")
            assert poll_until(lambda: stolen.of(keys.joints("bob")), 5)
            assert poll_until(lambda: heard.of(JOINTS), 5)
            assert poll_until(lambda: seen.of(keys.behaviour("bob")), 5)
            for _ in range(3):
                assert answers(reader) == [b"real"]  # never the thief's answer for alice
            assert stolen.of(JOINTS) == [] and seen.of(BEHAVIOUR) == []
