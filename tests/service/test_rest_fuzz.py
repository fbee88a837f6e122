"""REST fuzzing: schemathesis generates requests from the service's own OpenAPI, over real
HTTP, against a service flying a hovering simulated vehicle.

Seeded (``derandomize``) and bounded (``EXAMPLES`` valid and as many invalid cases per
operation, ~600 requests in all, ~20 s). Every response must be documented and never a
5xx; without the token no request changes anything but a stop (which needs none); with it,
the control endpoints that fuzzing may call (all but ``land``) only ever stop, so the
vehicle hovers where it was; the hub's counters add up.
"""

from __future__ import annotations

import math

import httpx
import pytest

schemathesis = pytest.importorskip("schemathesis")
pytest.importorskip("zenoh")

from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis.errors import Unsatisfiable  # noqa: E402

from service.testing import poll_until, service_in_thread  # noqa: E402
from sim import SimSettings, running  # noqa: E402
from sim.testing import free_udp_port  # noqa: E402

TOKEN = "fuzz-token-1234"
READ_TOKEN = "fuzz-reader-5678"
EXAMPLES = 25
NOT_FUZZED = {"GET /events", "POST /control/land"}  # an endless stream; a real landing


@pytest.fixture(scope="module")
def hovering():
    """A simulated vehicle hovering 5 m up, and the service connected to it."""
    with running(SimSettings(base_port=free_udp_port(), speed=2.0, estimator_ready_s=0.3)) as sim:
        with service_in_thread(
            token=TOKEN, read_token=READ_TOKEN, drone_url=sim.connection_urls[0]
        ) as (service, url):
            assert poll_until(lambda: service.drone.state.connected, 30)
            sim.call(lambda: sim.vehicles[0].place_in_air(0.0, 0.0, 5.0))
            assert poll_until(lambda: service.drone.state.in_air, 30)
            yield sim, service, url


def _operations(schema):
    for result in schema.get_all_operations():
        operation = result.ok()
        if f"{operation.method.upper()} {operation.path}" not in NOT_FUZZED:
            yield operation


def _fuzz(url: str, headers: dict) -> dict[str, int]:
    schema = schemathesis.openapi.from_dict(httpx.get(f"{url}/openapi.json").json())
    statuses: dict[str, int] = {}
    cases = [
        operation.as_strategy(mode)
        for operation in _operations(schema)
        for mode in (schemathesis.GenerationMode.POSITIVE, schemathesis.GenerationMode.NEGATIVE)
    ]
    for strategy in cases:

        @given(case=strategy)
        @settings(
            max_examples=EXAMPLES,
            deadline=None,
            derandomize=True,
            database=None,
            suppress_health_check=list(HealthCheck),
        )
        def check(case) -> None:
            response = case.call_and_validate(base_url=url, headers=headers)
            key = f"{response.status_code}"
            statuses[key] = statuses.get(key, 0) + 1

        try:
            check()
        except Unsatisfiable:  # nothing to make invalid: an operation without parameters
            pass
    return statuses


def _rest(sim) -> tuple[float, float, float]:
    return tuple(sim.vehicles[0].state.position)


def test_fuzzed_requests_without_the_token_change_nothing(hovering):
    sim, service, url = hovering
    before = _rest(sim)
    statuses = _fuzz(url, headers={})
    assert not any(s.startswith("5") for s in statuses), statuses
    assert statuses.get("401", 0) > 0  # the control endpoints refused, every time
    assert {i["action"] for i in service.intents} <= {"stop"}  # the stop needs no token
    assert service.drone.state.in_air and math.dist(_rest(sim), before) < 1.0
    m = service.hub.metrics
    assert m.frames_in == m.frames_accepted + m.frames_dropped + m.frames_rejected


def test_fuzzed_control_with_the_token_only_ever_stops_the_hover(hovering):
    sim, service, url = hovering
    before = _rest(sim)
    statuses = _fuzz(url, headers={"Authorization": f"Bearer {TOKEN}"})
    assert not any(s.startswith("5") for s in statuses), statuses
    assert statuses.get("200", 0) > 0 and statuses.get("422", 0) > 0
    actions = {i["action"] for i in service.intents}
    assert actions <= {"stop"}, actions  # gestures may be switched on, but nobody mimes
    assert service.drone.state.in_air and math.dist(_rest(sim), before) < 1.0


def test_fuzzed_requests_with_the_read_token_read_and_change_nothing(hovering):
    """Issue 19: a read token (a leaked one) reads, and can do no more than anyone."""
    sim, service, url = hovering
    before, intents = _rest(sim), len(service.intents)
    statuses = _fuzz(url, headers={"Authorization": f"Bearer {READ_TOKEN}"})
    assert not any(s.startswith("5") for s in statuses), statuses
    assert statuses.get("200", 0) > 0 and statuses.get("401", 0) > 0  # reads yes, control no
    assert {i["action"] for i in list(service.intents)[intents:]} <= {"stop"}
    assert service.drone.state.in_air and math.dist(_rest(sim), before) < 1.0


def test_fuzzed_requests_from_another_origin_change_nothing_at_all(hovering):
    """Issue 19, finding 7: a page on another site could stop the drone and latch gestures
    off (a text/plain POST). With the operator token even, a cross-origin request changes
    nothing: not even a stop is made."""
    sim, service, url = hovering
    before, intents = _rest(sim), len(service.intents)
    enabled, controller = service.gate.enabled, service.gate.controller
    headers = {"Authorization": f"Bearer {TOKEN}", "Origin": "http://evil.example"}
    statuses = _fuzz(url, headers=headers)
    assert not any(s.startswith("5") for s in statuses), statuses
    assert statuses.get("403", 0) > 0
    assert len(service.intents) == intents  # no stop, no land, nothing
    assert (service.gate.enabled, service.gate.controller) == (enabled, controller)
    assert service.drone.state.in_air and math.dist(_rest(sim), before) < 1.0
