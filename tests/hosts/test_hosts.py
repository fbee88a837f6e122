"""pantomime over several hosts: network namespaces on a virtual switch (``tests/hosts/netns``).

=========  ==================================================================================
router     the upstream ``zenohd`` (1.10.2, ``make zenohd``) with ``pantomime router
           --zenohd-config``'s config, or, where that binary is not installed, the same policy
           in pantomime's Python router (the run says which)
tracker    ``pantomime publish`` replaying a scripted person (alice) in real time, as a client
           of the router with the tracker's credentials
service    ``pantomime serve``: client of the router, MAVSDK listening for the vehicle, REST
service2   a second ``pantomime serve`` (no vehicle), as another service user
vehicle    ``pantomime sim run`` hovering 5 m up, sending MAVLink to the service's host
(this)     the test process, on the switch too: REST calls, an operator's Zenoh session
=========  ==================================================================================

Scenarios, in order: both services answer the same queries; the attacks of issue 19 from
the network (a tracker on another user's keys, a service login read and spoken with from
another host, the browser surface, a spoofed vehicle); the tracker's host cut off (the
drone hovers: the stall failsafe) and back (the stream resumes); the router killed and
restarted (clients reconnect, the stream resumes); the vehicle's link cut and restored (a
stop asked for meanwhile goes out when it is back, nothing stale flies); last, the service
killed (the vehicle lands by the failsafe the service set at connect). About 2 minutes.
Run with ``make hosts-test`` (root; skipped with the reason where namespaces cannot be made).
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import shutil
import signal
import socket
import sys
import time
from pathlib import Path

import httpx
import pytest

zenoh = pytest.importorskip("zenoh")

from contract import keys  # noqa: E402
from contract.session import AccessPolicy, Credentials, make_config  # noqa: E402
from service.router import zenohd_config  # noqa: E402
from service.testing import poll_until  # noqa: E402

from .netns import Network, can_make_hosts, reachable  # noqa: E402

pytestmark = [
    pytest.mark.hosts,
    pytest.mark.skipif(bool(can_make_hosts()), reason=can_make_hosts() or "ok"),
]

TOKEN = "hosts-test-token"
PASSWORDS = {
    "pantomime": "service-password",
    "pantomime2": "service2-password",
    "tracker": "tracker-password",
    "operator": "operator-password",
    "bob-cam": "bob-tracker-password",
    "pantomime3": "service3-password",  # a service login for bob only, no service running
}
SERVICES = {"pantomime": ["*"], "pantomime2": ["*"], "pantomime3": ["bob"]}
TRACKERS = {"tracker": ["alice"], "bob-cam": ["bob"]}  # each tracker login its own people
ZENOH, REST, MAVLINK = 7447, 8000, 14540


def zenohd_binary() -> str | None:
    """zenohd, unless absent or PANTOMIME_HOSTS_ROUTER=python asks for the Python router."""
    if os.environ.get("PANTOMIME_HOSTS_ROUTER") == "python":
        return None
    found = shutil.which("zenohd") or str(Path.home() / ".cargo/bin/zenohd")
    return found if Path(found).is_file() else None


class Deployment:
    def __init__(self, tmp: Path):
        self.tmp = tmp
        self.net = Network()
        for name in ("router", "tracker", "service", "service2", "vehicle"):
            self.net.add_host(name)
        self.me = self.net.join()
        self.addr = {name: host.address for name, host in self.net.hosts.items()}
        self.router_endpoint = f"tcp/{self.addr['router']}:{ZENOH}"
        self.users = tmp / "users.txt"
        self.users.write_text("".join(f"{u}:{p}\n" for u, p in PASSWORDS.items()))
        self.rest = f"http://{self.addr['service']}:{REST}"
        self.rest2 = f"http://{self.addr['service2']}:{REST}"
        self.flight_log = tmp / "flight.csv"
        self.services: dict[str, object] = {}
        self.router_kind = "zenohd" if zenohd_binary() else "python"

    def log(self, name: str) -> Path:
        return self.tmp / f"{name}.log"

    def start_router(self) -> None:
        listen = [self.router_endpoint]
        policy = AccessPolicy(self.users, SERVICES, TRACKERS)
        binary = zenohd_binary()
        if binary:
            config = self.tmp / "zenohd.json5"
            config.write_text(json.dumps(zenohd_config(listen, policy)))
            argv = [binary, "-c", str(config)]
        else:
            argv = [sys.executable, "-m", "cli", "router", "--listen", listen[0],
                    "--users-file", str(self.users), "--services", "pantomime,pantomime2",
                    "--services", "pantomime3=bob", "--trackers", "tracker=alice",
                    "--trackers", "bob-cam=bob"]  # fmt: skip
        self.router = self.net.start("router", argv, self.log("router"))
        assert poll_until(lambda: reachable(self.addr["router"], ZENOH), 30), self.tail("router")

    def start_service(self, host: str, user: str, vehicle: bool) -> None:
        settings = self.tmp / f"{host}.toml"
        settings.write_text(
            "\n".join(
                [
                    'host = "0.0.0.0"',
                    f"port = {REST}",
                    'zenoh_mode = "client"',
                    "zenoh_listen = []",
                    f'zenoh_connect = ["{self.router_endpoint}"]',
                    f'zenoh_user = "{user}"',
                    f'drone_url = "udpin://0.0.0.0:{MAVLINK}"' if vehicle else 'drone_url = ""',
                    "vehicle_network_trusted = true",
                    "stall_s = 1.0",
                ]
            )
        )
        env = {"PANTOMIME_TOKEN": TOKEN, "PANTOMIME_ZENOH_PASSWORD": PASSWORDS[user]}
        argv = [sys.executable, "-m", "cli", "serve", "--config", str(settings)]
        self.services[host] = self.net.start(host, argv, self.log(host), env)

    def start(self) -> None:
        self.start_router()
        self.start_service("service", "pantomime", vehicle=True)
        self.start_service("service2", "pantomime2", vehicle=False)
        self.net.start(
            "vehicle",
            [sys.executable, "-m", "cli", "sim", "run", "--host", self.addr["service"],
             "--base-port", str(MAVLINK), "--ready-after", "0.5", "--start-in-air", "5",
             "--log", str(self.flight_log)],
            self.log("vehicle"),
        )  # fmt: skip
        for url in (self.rest, self.rest2):
            assert poll_until(lambda u=url: self.get(u, "/health"), 90), self.tail("service")
        self.tracker = self.net.start(
            "tracker",
            [sys.executable, "-m", "cli", "publish", "--scripted", "hover", "--loop", "100",
             "--user", "alice", "--mode", "client", "--connect", self.router_endpoint,
             "--zenoh-user", "tracker", "--wait", "60"],
            self.log("tracker"),
            {"PANTOMIME_ZENOH_PASSWORD": PASSWORDS["tracker"]},
        )  # fmt: skip
        connected = lambda: (self.get(self.rest, "/health") or {}).get("drone") == "connected"  # noqa: E731
        assert poll_until(connected, 60), self.tail("service") + self.tail("vehicle")
        assert poll_until(lambda: self.accepted() > 60, 60), self.tail("tracker")

    def get(self, base: str, path: str):
        try:
            reply = httpx.get(
                base + path, timeout=2.0, headers={"Authorization": f"Bearer {TOKEN}"}
            )
        except httpx.HTTPError:
            return None
        return reply.json() if reply.status_code == 200 else None

    def post(self, path: str, body: dict | None = None) -> httpx.Response:
        headers = {"Authorization": f"Bearer {TOKEN}"}
        return httpx.post(self.rest + path, json=body, headers=headers, timeout=5.0)

    def accepted(self, base: str | None = None) -> int:
        return (self.get(base or self.rest, "/metrics") or {}).get("frames_accepted", 0)

    def drone(self) -> dict:
        return self.get(self.rest, "/drone") or {}

    def commands(self) -> list[dict]:
        return (self.get(self.rest, "/commands") or {}).get("commands", [])

    def tail(self, name: str) -> str:
        text = self.log(name).read_text() if self.log(name).exists() else ""
        return f"\n--- {name}:\n{text[-3000:]}"


@pytest.fixture(scope="module")
def world(tmp_path_factory):
    deployment = Deployment(tmp_path_factory.mktemp("hosts"))
    try:
        deployment.start()
        yield deployment
    finally:
        deployment.net.close()
    print(f"\nhosts test: router was {deployment.router_kind}")


def _speed(drone: dict) -> float:
    velocity = drone.get("velocity_ned") or (math.inf, 0.0, 0.0)
    return math.hypot(*velocity)


def test_only_credentialed_sessions_join_and_both_services_answer_the_same_queries(world):
    with pytest.raises(zenoh.ZError):
        zenoh.open(make_config("client", connect=[world.router_endpoint]))
    operator = Credentials("operator", PASSWORDS["operator"])
    config = make_config("client", connect=[world.router_endpoint], credentials=operator)
    with zenoh.open(config) as session:

        def replies() -> list:
            every = zenoh.ConsolidationMode.NONE  # one answer per service, not the latest
            return [
                r for r in session.get(keys.behaviour("alice"), timeout=5.0, consolidation=every)
                if r.ok
            ]  # fmt: skip

        assert poll_until(lambda: len(replies()) == 2, 30)
        answers = replies()
        assert len({str(r.replier_id.zid) for r in answers}) == 2  # two services
        assert {json.loads(r.ok.payload.to_bytes())["user"] for r in answers} == {"alice"}
        session.put(keys.joints("alice"), b"forged by an operator")  # not a tracker: refused
        replies()
    for base in (world.rest, world.rest2):
        assert world.get(base, "/metrics")["frames_dropped"] == 0


def test_the_trackers_host_cut_off_hovers_the_drone_and_the_stream_resumes(world):
    assert world.post("/control/take", {"user": "alice"}).status_code == 200
    assert world.post("/control/gestures", {"enabled": True}).status_code == 200
    world.net.cut("tracker")
    failsafe = lambda: [  # noqa: E731
        i
        for i in (world.get(world.rest, "/commands") or {}).get("intents", [])
        if i["source"] == "safety"
    ]
    assert poll_until(failsafe, 15), world.tail("service")  # stall_s 1 s + a tick
    assert "stalled" in failsafe()[-1]["reason"]
    assert poll_until(lambda: _speed(world.drone()) < 0.3, 15)
    assert world.drone()["in_air"]
    before = world.accepted()
    world.net.restore("tracker")
    assert poll_until(lambda: world.accepted() > before + 30, 60), world.tail("tracker")
    assert world.tracker.poll() is None  # the tracker rode it out


def test_the_router_killed_and_restarted_and_everyone_reconnects(world):
    world.router.send_signal(signal.SIGKILL)
    world.router.wait(10)
    time.sleep(2.0)  # the outage itself: nothing to wait for, the router is gone
    frozen = world.accepted()
    assert not reachable(world.addr["router"], ZENOH)
    world.start_router()
    assert poll_until(lambda: world.accepted() > frozen + 30, 60), (
        world.tail("service") + world.tail("tracker") + world.tail("router")
    )
    assert poll_until(lambda: world.accepted(world.rest2) > 0, 30)
    assert world.tracker.poll() is None


def test_a_stop_asked_for_while_the_vehicle_link_is_down_goes_out_when_it_is_back(world):
    world.net.cut("vehicle")
    assert poll_until(lambda: (world.get(world.rest, "/health") or {})["drone"] == "lost", 20)
    asked = time.time()
    assert world.post("/control/stop").status_code == 200  # gestures off too
    time.sleep(1.0)  # the link is down: nothing can happen, and nothing must be recorded
    assert not [c for c in world.commands() if c["started"] >= asked and c["result"] == "ok"]
    world.net.restore("vehicle")
    assert poll_until(
        lambda: (world.get(world.rest, "/health") or {}).get("drone") == "connected", 30
    )

    def the_stop() -> list:
        return [
            c for c in world.commands()
            if c["intent"]["action"] == "stop" and c["started"] >= asked
        ]  # fmt: skip

    assert poll_until(lambda: the_stop() and the_stop()[-1]["result"] == "ok", 30), (
        world.commands()[-5:]
    )
    flown = {c["intent"]["action"] for c in world.commands() if c["result"] == "ok"}
    assert flown <= {"stop", "hover"}  # nothing stale: no take-off, summon, circle, land
    drone = world.drone()
    assert drone["in_air"] and _speed(drone) < 0.3


# -- issue 19: the attacks, from the network ----------------------------------------------------


def _session(world, user: str):
    credentials = Credentials(user, PASSWORDS[user])
    config = make_config("client", connect=[world.router_endpoint], credentials=credentials)
    return zenoh.open(config)


def test_a_tracker_puts_on_another_users_keys_in_vain(world):
    """Finding 1 and 8: bob's tracker on alice's joints (a take-off, stamped 4 s ahead, a
    position far out) and on her view."""
    from contract.payload import encode_frame
    from tracker.scripted_mime import scripted_session

    track, _ = scripted_session(("take_off",), random_state=7)
    with _session(world, "bob-cam") as bob:
        joints = bob.declare_publisher(keys.joints("alice"))
        assert poll_until(lambda: joints.matching_status.matching, 10)  # a listener is there
        for i, frame in enumerate(track.positions[:90]):
            joints.put(encode_frame(time.monotonic() + 4.0 + i / 30, frame, user_ned=(9, 9, 0)))
            time.sleep(1 / 30)
        bob.put(keys.view("alice"), b"\xff\xd8\xff bob's picture")
        list(bob.get(keys.behaviour("alice"), timeout=5.0))  # after its puts
    time.sleep(1.0)
    current = world.get(world.rest, "/behaviour/alice")
    assert current is not None and current["user_ned"] is None  # none of bob's frames in
    history = world.get(world.rest, "/history/alice?limit=200") or []
    assert not any(d["user_ned"] for d in history)
    assert world.get(world.rest, "/view/alice") is None  # 404: no view of alice at all


def test_a_service_login_from_another_host_reads_and_speaks_for_its_own_users_only(world):
    """Finding 9: a service's login used from another host read every joint frame and
    answered the behaviour query. ``pantomime3`` serves bob only."""
    heard: list[str] = []
    with _session(world, "pantomime3") as thief:
        thief.declare_subscriber(keys.ALL_JOINTS, lambda s: heard.append(str(s.key_expr)))
        thief.declare_queryable(
            keys.ALL_BEHAVIOURS, lambda q: q.reply(keys.behaviour("alice"), b'{"forged": 1}')
        )
        thief.put(keys.behaviour("alice"), b'{"behaviour": "take_off"}')
        time.sleep(2.0)  # alice's tracker streams meanwhile
        with _session(world, "operator") as operator:
            every = zenoh.ConsolidationMode.NONE
            replies = [
                r.ok.payload.to_bytes()
                for r in operator.get(keys.behaviour("alice"), timeout=5.0, consolidation=every)
                if r.ok
            ]  # fmt: skip
    assert heard == []  # not one of alice's frames
    assert replies and all(b"forged" not in r for r in replies)


def test_the_browser_surface_from_another_host(world):
    """Finding 5 and 7, over the network: no read without a token, no cross-origin stop, no
    foreign Host, event streams bounded per client."""
    assert httpx.get(world.rest + "/metrics", timeout=5).status_code == 401
    assert httpx.get(world.rest + "/view/alice", timeout=5).status_code == 401
    evil = {"Origin": "http://evil.example", "Content-Type": "text/plain"}
    assert httpx.post(world.rest + "/control/stop", headers=evil, timeout=5).status_code == 403
    host = {"Host": "evil.example"}
    assert httpx.get(world.rest + "/health", headers=host, timeout=5).status_code == 400
    auth = {"Authorization": f"Bearer {TOKEN}"}
    with httpx.Client(timeout=5) as http, contextlib.ExitStack() as streams:
        codes = []
        for _ in range(5):
            stream = http.stream("GET", world.rest + "/events", headers=auth)
            codes.append(streams.enter_context(stream).status_code)
    assert codes == [200, 200, 200, 200, 429]  # 4 a client


def test_a_spoofed_vehicle_on_the_network_is_refused(world):
    """Finding 4: a host that sends heartbeats as system 1 and positions 1 km north to the
    service's MAVLink port is never the vehicle."""
    from pymavlink.dialects.v20 import common as mavlink

    from sim.vehicle import PX4_HOME

    before = world.drone().get("refused_messages", 0)
    mav = mavlink.MAVLink(None, srcSystem=1, srcComponent=1)
    lat, lon, alt = PX4_HOME
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sock:
        far_north = int((lat + 0.009) * 1e7)  # 1 km
        for i in range(40):
            position = (i * 50, far_north, int(lon * 1e7), int((alt + 5) * 1000), 5000, 0, 0, 0, 0)
            for msg in (
                mav.heartbeat_encode(2, 12, 0x9D, 0, 4),
                mav.global_position_int_encode(*position),
            ):
                sock.sendto(msg.pack(mav), (world.addr["service"], MAVLINK))
                mav.seq = (mav.seq + 1) % 256
            time.sleep(0.05)
    drone = world.drone()
    assert drone["connected"] and abs(drone["field_ned"][0]) < 20.0  # not 1 km north
    assert drone["refused_messages"] > before
    assert drone["vehicle"].startswith("system 1 component 1 at " + world.addr["vehicle"])


def test_the_service_killed_the_vehicle_lands_by_its_own_failsafe(world):
    """Finding 10, last (it ends the deployment): SIGKILL to the service; the vehicle's own
    link-loss failsafe, set by the service at connect, lands it (it used to hover on)."""
    from sim.flightlog import read_flight_log

    assert "land after 5 s" in world.drone()["link_loss_failsafe"]
    killed = time.monotonic()
    world.services["service"].send_signal(signal.SIGKILL)

    def mode() -> str:
        rows = read_flight_log(world.flight_log)
        return rows[-1]["mode"] if rows else ""

    assert poll_until(lambda: mode() == "LAND", 20), mode()
    assert 5.0 < time.monotonic() - killed < 12.0
