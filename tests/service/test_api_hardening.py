"""REST under stress: control while the live event stream is open (asyncio debug on), one
shape for every 422, no request body echoed back, bodies over the limit refused."""

import asyncio
import contextlib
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
                async with http.stream("GET", "/events", headers=GOOD) as events:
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
                    await http.get("/history/alice", params={"limit": 0}, headers=GOOD),
                    await http.get("/history/alice", params={"limit": "NaN"}, headers=GOOD),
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


# -- issue 19: the browser surface and the reads -------------------------------------------

READ_TOKEN = "read-token-456"


def _served(**extra) -> ServiceSettings:
    values = dict(port=0, token=TOKEN, drone_url=None, zenoh_listen=[loopback_endpoint()])
    return ServiceSettings(**{**values, **extra})


def test_reads_need_the_operator_or_the_read_token(model):
    """Finding 7: ``/events`` (people's skeletons) and ``/view/<user>`` needed no token."""

    async def scenario():
        async with serving(_served(read_token=READ_TOKEN), **model) as (_, url):
            async with httpx.AsyncClient(base_url=url, timeout=10) as http:
                answers = {}
                for path in ("/metrics", "/users", "/behaviour", "/behaviour/alice",
                             "/history/alice", "/commands", "/view/alice", "/control",
                             "/events"):  # fmt: skip
                    codes = []
                    for headers in ({}, {"Authorization": "Bearer wrong-token"},
                                    {"Authorization": f"Bearer {READ_TOKEN}"}, GOOD):  # fmt: skip
                        async with http.stream("GET", path, headers=headers) as reply:
                            codes.append(reply.status_code)
                    answers[path] = codes
                health = (await http.get("/health")).status_code
                console = (await http.get("/console/")).status_code
                # the read token reads, it does not control
                take = await http.post(
                    "/control/take",
                    json={"user": "a"},
                    headers={"Authorization": f"Bearer {READ_TOKEN}"},
                )
        return answers, health, console, take.status_code

    answers, health, console, take = asyncio.run(scenario())
    for path, (none, wrong, reader, operator) in answers.items():
        assert none == 401 and wrong == 401, path
        assert reader not in (401, 403) and operator not in (401, 403), path
    assert health == 200 and console == 200 and take == 401


def test_a_cross_origin_request_changes_nothing_and_a_foreign_host_is_refused(model):
    """Finding 7: a cross-origin ``text/plain`` POST /control/stop returned 200 and latched
    gestures off; any ``Host`` was accepted (DNS rebinding)."""

    async def scenario():
        async with serving(_served(gesture_control=True), **model) as (service, url):
            port = url.rsplit(":", 1)[1]
            async with httpx.AsyncClient(base_url=url, timeout=10) as http:
                plain = {"Content-Type": "text/plain"}
                evil = await http.post("/control/stop", content=b"x", headers={
                    **plain, "Origin": "http://evil.example"})  # fmt: skip
                fetched = await http.post("/control/stop", headers={"Sec-Fetch-Site": "cross-site"})
                operator = await http.post("/control/gestures", json={"enabled": False}, headers={
                    **GOOD, "Origin": "http://evil.example"})  # fmt: skip
                still_on = service.gate.enabled
                rebound = await http.get("/health", headers={"Host": f"evil.example:{port}"})
                mine = {"Origin": f"http://127.0.0.1:{port}", "Sec-Fetch-Site": "same-origin"}
                same = await http.post("/control/stop", headers=mine)
                page = await http.get("/console/")
        return evil, fetched, operator, still_on, rebound, same, page, service.gate.enabled

    evil, fetched, operator, still_on, rebound, same, page, after = asyncio.run(scenario())
    assert evil.status_code == 403 and fetched.status_code == 403 and operator.status_code == 403
    assert still_on  # nothing cross-origin latched gestures off
    assert rebound.status_code == 400
    assert same.status_code == 200 and not after  # the console's own stop works
    csp = page.headers["content-security-policy"]
    assert "frame-ancestors 'none'" in csp and "default-src 'self'" in csp
    assert page.headers["x-frame-options"] == "DENY"
    assert page.headers["x-content-type-options"] == "nosniff"


def test_event_streams_are_bounded_in_all_and_by_client(model):
    """Finding 5: every ``/events`` connection was served (8,000 of them: the stop answered
    after 4.3 s). Now at most ``max_event_streams``, ``max_event_streams_per_client`` each."""

    async def scenario():
        settings = _served(max_event_streams=3, max_event_streams_per_client=2)
        async with serving(settings, **model) as (service, url):
            async with httpx.AsyncClient(base_url=url, timeout=10) as http:
                async with contextlib.AsyncExitStack() as stack:
                    codes = []
                    for _ in range(3):
                        reply = await stack.enter_async_context(
                            http.stream("GET", "/events", headers=GOOD)
                        )
                        codes.append(reply.status_code)
                    listening = len(service._listeners)
                stop = await http.post("/control/stop")
                await asyncio.sleep(0.2)
                async with http.stream("GET", "/events", headers=GOOD) as again:
                    codes.append(again.status_code)
                for _ in range(6):  # streams closed at once give their place back
                    async with http.stream("GET", "/events", headers=GOOD) as brief:
                        codes.append(brief.status_code)
                await asyncio.sleep(0.2)
                left = len(service._listeners)
        return codes, listening, stop.status_code, left

    codes, listening, stop, left = asyncio.run(scenario())
    assert codes == [200, 200, 429, 200] + [200] * 6 and listening == 2 and stop == 200
    assert left == 0
