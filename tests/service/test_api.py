"""REST over real HTTP (uvicorn on a free port) with joints arriving over real Zenoh."""

import asyncio
import json

import httpx
import pytest

zenoh = pytest.importorskip("zenoh")

from contract import keys  # noqa: E402
from contract.payload import encode_frame  # noqa: E402
from contract.session import make_config  # noqa: E402
from service.main import serving  # noqa: E402
from service.settings import ServiceSettings  # noqa: E402
from service.testing import loopback_endpoint  # noqa: E402
from tracker.publish import drain, wait_for_subscriber  # noqa: E402
from tracker.scripted_mime import scripted_session  # noqa: E402

TOKEN = "test-token-123"


USER_NED = (6.0, -2.0, 0.0)


def _settings(endpoint: str, **extra) -> ServiceSettings:
    values = {"port": 0, "token": TOKEN, "drone_url": None, "zenoh_listen": [endpoint]}
    return ServiceSettings(**{**values, **extra})


async def _publish_mime(endpoint: str, user: str, behaviours=("take_off",)) -> int:
    """Publish a scripted session (and one broken payload); return how many frames were sent."""
    track, _ = scripted_session(behaviours, random_state=2)
    block = zenoh.CongestionControl.BLOCK  # a test must not lose frames to its own burst

    def publish():
        with zenoh.open(make_config(connect=[endpoint])) as session:
            publisher = session.declare_publisher(keys.joints(user), congestion_control=block)
            assert wait_for_subscriber(publisher, 10.0)
            for seq, (t, frame) in enumerate(zip(track.times, track.positions, strict=True)):
                publisher.put(encode_frame(t, frame, seq, user_ned=USER_NED))
            publisher.put(b"{broken")
            drain(session, user)  # the service has them all before the session closes

    await asyncio.get_running_loop().run_in_executor(None, publish)
    return track.n_frames + 1


def test_read_endpoints_follow_the_joint_stream(model):
    async def scenario():
        endpoint = loopback_endpoint()
        async with serving(_settings(endpoint), **model) as (service, url):
            reader = {"Authorization": f"Bearer {TOKEN}"}
            async with httpx.AsyncClient(base_url=url, headers=reader) as http:
                assert (await http.get("/health")).json()["drone"] == "none"
                assert (await http.get("/users")).json() == []
                assert (await http.get("/behaviour/alice")).status_code == 404
                assert (await http.get("/behaviour/not a user")).status_code in (404, 422)
                assert (await http.get("/drone")).status_code == 404
                assert (await http.get("/history/alice")).status_code == 404
                assert (await http.get("/history/alice", params={"limit": 0})).status_code == 422
                openapi = (await http.get("/openapi.json")).json()
                assert "/behaviour/{user}" in openapi["paths"]
                sent = await _publish_mime(endpoint, "alice")
                for _ in range(50):
                    if service.hub.metrics.frames_in >= sent:
                        break
                    await asyncio.sleep(0.1)
                assert (await http.get("/users")).json() == ["alice"]
                current = (await http.get("/behaviour/alice")).json()
                assert current["user"] == "alice" and "take_off" in current["probabilities"]
                assert current["user_ned"] == list(USER_NED)  # where the tracker says alice is
                history = (await http.get("/history/alice", params={"limit": 200})).json()
                assert any(d["behaviour"] == "take_off" for d in history)
                metrics = (await http.get("/metrics")).json()
                assert metrics["frames_in"] == sent and metrics["frames_dropped"] == 1
                overall = (await http.get("/behaviour")).json()
                assert set(overall["users"]) == {"alice"}

    asyncio.run(scenario())


def test_control_needs_the_token_and_refuses_bad_requests(model):
    async def scenario():
        async with serving(_settings(loopback_endpoint()), **model) as (service, url):
            async with httpx.AsyncClient(base_url=url) as http:
                body = {"user": "alice"}
                assert (await http.post("/control/take", json=body)).status_code == 401
                wrong = {"Authorization": "Bearer nope-nope-nope"}
                assert (
                    await http.post("/control/take", json=body, headers=wrong)
                ).status_code == 401
                good = {"Authorization": f"Bearer {TOKEN}"}
                reply = await http.post("/control/take", json=body, headers=good)
                assert reply.status_code == 200 and reply.json()["controller"] == "alice"
                bad_user = await http.post("/control/take", json={"user": "a/b*"}, headers=good)
                assert bad_user.status_code == 422
                broken = await http.post(
                    "/control/take",
                    content=b"{",
                    headers={**good, "content-type": "application/json"},
                )
                assert broken.status_code == 422
                enabled = await http.post("/control/gestures", json={"enabled": True}, headers=good)
                assert enabled.json()["gesture_control"] is True
                assert (await http.post("/control/land")).status_code == 401
                assert not service.intents  # a refused land asked nothing of the drone
                # The stop needs no token (and a wrong one does not stop it).
                stopped = await http.post("/control/stop", headers=wrong)
                assert stopped.status_code == 200 and stopped.json()["action"] == "stop"
                assert (await http.get("/control", headers=good)).json()["gesture_control"] is False
                intents = (await http.get("/commands", headers=good)).json()["intents"]
                assert [i["action"] for i in intents] == ["stop"]
            assert service.gate.enabled is False

    asyncio.run(scenario())


def test_without_a_configured_token_control_is_refused_but_stop_works(model):
    async def scenario():
        async with serving(_settings(loopback_endpoint(), token=None), **model) as (service, url):
            async with httpx.AsyncClient(base_url=url) as http:
                for path, body in (("take", {"user": "alice"}), ("gestures", {"enabled": True})):
                    reply = await http.post(
                        f"/control/{path}", json=body, headers={"Authorization": "Bearer x"}
                    )
                    assert reply.status_code == 503, path
                assert (await http.post("/control/land")).status_code == 503
                assert service.gate.controller is None and not service.gate.enabled
                assert (await http.post("/control/stop")).status_code == 200
                assert [i["action"] for i in service.intents] == ["stop"]

    asyncio.run(scenario())


def test_live_events_stream_decisions(model):
    async def scenario():
        endpoint = loopback_endpoint()
        async with serving(_settings(endpoint), **model) as (_, url):
            async with httpx.AsyncClient(base_url=url, timeout=10) as http:
                reader = {"Authorization": f"Bearer {TOKEN}"}
                async with http.stream("GET", "/events", headers=reader) as stream:
                    publisher = asyncio.create_task(_publish_mime(endpoint, "bob"))
                    first, event = None, None
                    async for line in stream.aiter_lines():
                        if line.startswith("data: "):
                            event = json.loads(line[6:])
                            first = first or event
                            if event["type"] == "decision":
                                break
                    await publisher
        assert first is not None and first["type"] == "hello"  # the state to start from
        assert event is not None and event["type"] == "decision" and event["user"] == "bob"

    asyncio.run(scenario())
