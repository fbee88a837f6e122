"""The live event stream the console reads (``GET /events``), the annotated-frame hook and
the console's static files, over real HTTP with joints and views arriving over real Zenoh."""

import asyncio
import json
import math

import cv2
import httpx
import numpy as np
import pytest

zenoh = pytest.importorskip("zenoh")

from contract import keys  # noqa: E402
from contract.payload import encode_frame  # noqa: E402
from contract.session import make_config  # noqa: E402
from recogniser.joints import JOINTS  # noqa: E402
from service.main import serving  # noqa: E402
from service.settings import ServiceSettings  # noqa: E402
from service.testing import loopback_endpoint, poll_until_async  # noqa: E402
from tracker.publish import publish_tracks, wait_for_subscriber  # noqa: E402
from tracker.scripted_mime import scripted_session  # noqa: E402

TOKEN = "events-token-123"
READER = {"Authorization": f"Bearer {TOKEN}"}


def _settings(endpoint: str, **extra) -> ServiceSettings:
    values = {"port": 0, "token": TOKEN, "drone_url": None, "zenoh_listen": [endpoint]}
    return ServiceSettings(**{**values, **extra})


async def _events(lines, until, limit: float = 20.0) -> list[dict]:
    """Events read from the lines of an open ``/events`` response (one ``aiter_lines()``
    for the whole response) until ``until(events)`` holds."""
    events: list[dict] = []

    async def read():
        kind = None
        async for line in lines:
            if line.startswith("event: "):
                kind = line[7:]
            elif line.startswith("data: "):
                event = json.loads(line[6:])
                assert event["type"] == kind
                events.append(event)
                if until(events):
                    return

    await asyncio.wait_for(read(), limit)
    return events


def test_the_stream_starts_with_a_hello_then_skeletons_refusals_and_status(model):
    endpoint = loopback_endpoint()
    track, _ = scripted_session(("take_off",), idle=(0.5, 0.6), random_state=2)
    track = track.between(track.times[0], track.times[0] + 3.0)  # 3 s in real time

    def person():
        with zenoh.open(make_config(connect=[endpoint])) as session:
            return publish_tracks(session, "erin", [track], wait_for_subscriber_s=10.0)

    async def scenario():
        async with serving(_settings(endpoint), **model) as (service, url):
            async with httpx.AsyncClient(base_url=url, timeout=30, headers=READER) as http:
                async with http.stream("GET", "/events") as stream:
                    lines = stream.aiter_lines()
                    hello = (await _events(lines, lambda e: True))[0]
                    frames = await asyncio.get_running_loop().run_in_executor(None, person)
                    decisions = service.hub.metrics.decisions
                    events = await _events(
                        lines,
                        # ... and a status snapshot after the last of them
                        lambda e: (
                            sum(x["type"] == "refusal" for x in e) >= decisions
                            and e[-1]["type"] == "status"
                        ),
                    )
        return hello, frames, decisions, events

    hello, frames, decisions, events = asyncio.run(scenario())
    assert hello["type"] == "hello" and hello["drone_configured"] is False
    assert set(hello["behaviours"]) == {"take_off", "land", "hover", "summon", "circle"}
    assert hello["settings"]["geofence_radius_m"] == 20.0 and hello["token_configured"]
    assert hello["status"]["control"] == {"gesture_control": False, "controller": None}
    by_type: dict[str, list[dict]] = {}
    for event in events:
        by_type.setdefault(event["type"], []).append(event)
    # Gesture control is off: every decision is refused, and each refusal says why.
    assert len(by_type["decision"]) == decisions > 0
    assert len(by_type["refusal"]) == decisions
    assert {r["refusal"] for r in by_type["refusal"]} == {"disabled"}
    # Skeletons: every joint, decimated from 30 frames a second.
    skeletons = by_type["skeleton"]
    assert 0 < len(skeletons) <= frames / 2
    assert all(set(s["joints"]) == set(JOINTS) and s["user"] == "erin" for s in skeletons)
    assert all(len(s["joints"]["hand_right"]) == 3 for s in skeletons)
    times = [s["time"] for s in skeletons]
    assert times == sorted(times)
    status = by_type["status"][-1]
    assert status["drone"] is None and "erin" in status["streams"]
    assert status["refusals"]["disabled"] == decisions


def test_an_annotated_frame_is_kept_served_and_announced(model):
    endpoint = loopback_endpoint()
    image = np.zeros((48, 64, 3), np.uint8)
    image[10:30, 20:50] = (0, 200, 0)
    jpeg = cv2.imencode(".jpg", image)[1].tobytes()

    async def scenario():
        async with serving(_settings(endpoint), **model) as (service, url):
            async with httpx.AsyncClient(base_url=url, timeout=30, headers=READER) as http:
                assert (await http.get("/view/frank")).status_code == 404
                async with http.stream("GET", "/events") as stream:
                    lines = stream.aiter_lines()
                    await _events(lines, lambda e: True)  # the hello
                    with zenoh.open(make_config(connect=[endpoint])) as tracker:
                        view = tracker.declare_publisher(keys.view("frank"))
                        assert wait_for_subscriber(view, 10.0)
                        view.put(jpeg)  # frank is not tracked yet: a view of nobody, dropped
                        # ...dropped before frank's first frame comes (else, arriving after
                        # it, it was kept as his view 1: a race, once in a full run)
                        assert await poll_until_async(
                            lambda: service.metrics()["views_dropped"] == 1, 5
                        )
                        tracker.put(keys.joints("frank"), encode_frame(0.0, np.zeros((11, 3))))
                        assert await poll_until_async(lambda: service.hub.users(), 5)
                        view.put(b"GIF89a not a jpeg")
                        view.put(b"\xff\xd8\xff" + bytes(keys.MAX_VIEW_BYTES))  # too large
                        view.put(jpeg)
                        events = await _events(lines, lambda e: e[-1]["type"] == "view")
                assert await poll_until_async(lambda: service.view("frank") is not None, 5)
                reply = await http.get("/view/frank")
                assert reply.status_code == 200 and reply.headers["content-type"] == "image/jpeg"
                assert reply.content == jpeg and reply.headers["x-sequence"] == "1"
                assert (await http.get("/view/no%20one")).status_code == 422
                metrics = (await http.get("/metrics")).json()
        return events, metrics

    events, metrics = asyncio.run(scenario())
    assert events[-1] == {"type": "view", "user": "frank", "sequence": 1, "bytes": len(jpeg)}
    assert metrics["views_dropped"] == 3


def test_the_console_is_served_and_an_open_stream_does_not_hold_up_shutdown(model):
    async def scenario():
        async with httpx.AsyncClient(timeout=10, follow_redirects=False) as http:
            async with serving(_settings(loopback_endpoint()), **model) as (_, url):
                home = await http.get(f"{url}/")
                assert home.status_code in (302, 307) and home.headers["location"] == "/console/"
                page = await http.get(f"{url}/console/")
                assert page.status_code == 200 and 'id="stop"' in page.text
                for asset in ("console.js", "draw.js", "commands.js", "control.js", "console.css"):
                    reply = await http.get(f"{url}/console/{asset}")
                    assert reply.status_code == 200 and reply.text, asset
                stream = await http.send(http.build_request("GET", f"{url}/events"), stream=True)
                lines = stream.aiter_lines()
                await _events(lines, lambda e: True)
            # The service has shut down with the stream open: the stream ended with it.
            rest = [line async for line in lines]
            await stream.aclose()
        return rest

    rest = asyncio.run(scenario())
    assert all(not line.startswith("event: hello") for line in rest)


def test_an_event_with_a_non_finite_number_is_still_json_a_browser_reads():
    from service.api import _sse

    event = {"type": "status", "drone": {"battery_percent": float("nan"), "v": [1.0, -math.inf]}}
    kind, data = _sse(event).strip().split("\n")
    assert kind == "event: status"
    parsed = json.loads(data[len("data: ") :], parse_constant=pytest.fail)  # no NaN literal
    assert parsed["drone"] == {"battery_percent": None, "v": [1.0, None]}


def test_a_flood_of_new_user_names_with_the_console_open_keeps_nothing_of_them(model):
    """Finding 6: with one listener, every new user name left an entry in the skeleton
    schedule (``_skeleton_due``) that was never pruned: +10.3 MB in 240 s of new names.
    Now each per-user map holds the hub's users only, and forgets a user with the hub."""
    endpoint = loopback_endpoint()
    frame = encode_frame(0.0, np.zeros((len(JOINTS), 3)))

    def flood():
        with zenoh.open(make_config(connect=[endpoint])) as session:
            publisher = session.declare_publisher(keys.joints("u0"))
            assert wait_for_subscriber(publisher, 10)
            for i in range(3000):
                session.put(keys.joints(f"u{i}"), frame)
                session.put(keys.view(f"u{i}"), b"\xff\xd8\xff" + bytes(10))
            # a round trip after the puts: they have all been handled
            list(session.get(keys.behaviour("u0"), timeout=5))

    async def scenario():
        async with serving(_settings(endpoint, max_users=4), **model) as (service, _):
            queue = service.listen()
            await asyncio.get_running_loop().run_in_executor(None, flood)
            await poll_until_async(lambda: service.hub.metrics.frames_in >= 3000, 10)
            await asyncio.sleep(0.5)  # a tick of the stream watcher has pruned
            service.unlisten(queue)
            return (
                set(service.hub.users()),
                set(service._skeleton_due),
                set(service._view_due),
                set(service._views),
                set(service.gate._runs) | set(service.gate._last_reason),
            )

    users, skeletons, view_due, views, gate = asyncio.run(scenario())
    assert len(users) <= 4
    assert skeletons <= users and view_due <= users and views <= users and gate <= users
