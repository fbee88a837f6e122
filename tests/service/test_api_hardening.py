"""REST under stress: control while the live event stream is open (asyncio debug on), one
shape for every 422, no request body echoed back, bodies over the limit refused."""

import asyncio
import json

import httpx
import pytest

pytest.importorskip("zenoh")

from contract.fitted import shipped_rejection
from recogniser.model import BehaviourModel
from recogniser.pipeline import fit_library
from recogniser.synthetic_flights import synthetic_behaviours
from service.api import MAX_BODY_BYTES
from service.main import serving
from service.settings import ServiceSettings
from service.testing import loopback_endpoint

TOKEN = "test-token-123"
GOOD = {"Authorization": f"Bearer {TOKEN}"}


@pytest.fixture(scope="module")
def model():
    pipeline, config = fit_library(synthetic_behaviours(40, random_state=0))
    return {
        "model": BehaviourModel.from_pipeline(pipeline).with_rejection(shipped_rejection()),
        "config": config,
    }


def _settings() -> ServiceSettings:
    return ServiceSettings(port=0, token=TOKEN, drone_url=None, zenoh_listen=[loopback_endpoint()])


@pytest.mark.timeout(60)
def test_control_works_while_the_event_stream_is_open_under_asyncio_debug(model):
    """Plain ``def`` handlers ran in a worker thread and touched the loop's queues from
    there: with /events open and asyncio debug on, POST /control/stop answered 500."""

    async def scenario():
        async with serving(_settings(), **model) as (service, url):
            async with httpx.AsyncClient(base_url=url, timeout=10) as http:
                async with http.stream("GET", "/events") as events:
                    lines = events.aiter_lines()
                    await asyncio.sleep(0)  # the stream is listening
                    answers = []
                    for path, body in [
                        ("/control/take", {"user": "alice"}),
                        ("/control/gestures", {"enabled": True}),
                        ("/control/stop", None),
                        ("/control/land", None),
                        ("/control/release", None),
                    ]:
                        reply = await http.post(path, json=body, headers=GOOD)
                        answers.append(reply.status_code)
                    seen: list[dict] = []

                    async def two_intents() -> None:
                        # The stream also carries the console's hello and status events.
                        async for line in lines:
                            if line.startswith("data: "):
                                event = json.loads(line[6:])
                                if event.get("type") == "intent":
                                    seen.append(event)
                            if len(seen) == 2:
                                return

                    await asyncio.wait_for(two_intents(), 10)
            assert answers == [200] * 5
            assert [e["action"] for e in seen] == ["stop", "land"]
            assert service.gate.enabled is False

    asyncio.run(scenario(), debug=True)


def test_every_422_has_one_shape_and_echoes_no_input(model):
    async def scenario():
        async with serving(_settings(), **model) as (_, url):
            async with httpx.AsyncClient(base_url=url) as http:
                secret = "s3cret-" + "x" * 2000
                replies = [
                    await http.post("/control/take", json={"user": "a/b*"}, headers=GOOD),
                    await http.post("/control/take", json={"user": "alice\n"}, headers=GOOD),
                    await http.post("/control/take", json={"user": "control"}, headers=GOOD),
                    await http.post("/control/take", json={"user": secret}, headers=GOOD),
                    await http.post("/control/take", json={}, headers=GOOD),
                    await http.post(
                        "/control/take",
                        content=b"{",
                        headers={**GOOD, "content-type": "application/json"},
                    ),
                    await http.post(  # not UTF-8: FastAPI's own 400 (found by the REST fuzz)
                        "/control/take",
                        content=b"\x13s\xff\x18\x1d\xfe",
                        headers={**GOOD, "content-type": "application/json"},
                    ),
                    await http.post("/control/gestures", json={"enabled": "yes"}, headers=GOOD),
                    await http.post("/control/gestures", json={"enabled": 1}, headers=GOOD),
                    await http.get("/history/alice", params={"limit": 0}),
                    await http.get("/history/alice", params={"limit": "NaN"}),
                ]
        for reply in replies:
            assert reply.status_code == 422, reply.text
            body = reply.json()
            assert set(body) == {"detail"} and body["detail"], body
            for error in body["detail"]:
                assert set(error) == {"loc", "msg", "type"}, error
                assert isinstance(error["loc"], list) and isinstance(error["msg"], str)
            assert "s3cret" not in reply.text

    asyncio.run(scenario())


def test_a_body_over_the_limit_is_refused_before_it_is_read(model):
    async def scenario():
        async with serving(_settings(), **model) as (service, url):
            async with httpx.AsyncClient(base_url=url) as http:
                big = b'{"user": "' + b"a" * MAX_BODY_BYTES + b'"}'
                json_headers = {**GOOD, "content-type": "application/json"}
                reply = await http.post("/control/take", content=big, headers=json_headers)

                async def chunks():
                    for _ in range(64):
                        yield b" " * 1024

                streamed = await http.post(
                    "/control/take",
                    content=chunks(),
                    headers={**GOOD, "content-type": "application/json"},
                )
            assert reply.status_code == 413 and streamed.status_code == 413
            assert service.gate.controller is None

    asyncio.run(scenario())
