"""The whole chain: joints published on Zenoh -> service -> MAVSDK -> the simulated vehicle.

Real parts only: the simulator on loopback UDP, the real ``mavsdk`` package, a real Zenoh
session on loopback TCP, the REST server on a free port. The person is scripted and
publishes in real time, as a tracker would.
"""

import asyncio
import threading

import httpx
import pytest

zenoh = pytest.importorskip("zenoh")
pytest.importorskip("mavsdk")

from contract import keys  # noqa: E402
from contract.fitted import shipped_rejection  # noqa: E402
from contract.session import make_config  # noqa: E402
from recogniser.model import BehaviourModel  # noqa: E402
from recogniser.pipeline import fit_library  # noqa: E402
from recogniser.synthetic_flights import synthetic_behaviours  # noqa: E402
from service.main import serving  # noqa: E402
from service.settings import ServiceSettings  # noqa: E402
from service.testing import loopback_endpoint, poll_until_async  # noqa: E402
from sim import SimSettings, running  # noqa: E402
from sim.testing import free_udp_port  # noqa: E402
from tracker.publish import publish_tracks, wait_for_subscriber  # noqa: E402
from tracker.scripted_mime import scripted_session  # noqa: E402

TOKEN = "end-to-end-token"


def _publish_real_time(endpoint: str, user: str, track) -> None:
    """Publish like a tracker: in real time, stamped with the publisher's monotonic clock."""
    with zenoh.open(make_config(connect=[endpoint])) as session:
        publish_tracks(session, user, [track], wait_for_subscriber_s=10.0)


def test_a_mimed_take_off_flies_the_vehicle_and_the_gates_hold(tmp_path):
    pipeline, config = fit_library(synthetic_behaviours(60, random_state=0))
    model = BehaviourModel.from_pipeline(pipeline).with_rejection(shipped_rejection())
    endpoint = loopback_endpoint()
    take_off, _ = scripted_session(("take_off",), idle=(1.0, 1.5), random_state=2)
    land, _ = scripted_session(("land",), idle=(1.0, 1.5), random_state=3)

    async def scenario():
        with running(
            SimSettings(base_port=free_udp_port(), speed=1.0, estimator_ready_s=0.5)
        ) as sim:
            settings = ServiceSettings(
                port=0,
                token=TOKEN,
                drone_url=sim.connection_urls[0],
                zenoh_listen=[endpoint],
                stall_s=1.0,
                user_position_ned=(8.0, 0.0, 0.0),  # take-off is refused beside the user
            )
            async with serving(settings, model=model, config=config) as (service, url):
                assert await service.drone.wait_connected(20.0)
                loop = asyncio.get_running_loop()
                auth = {"Authorization": f"Bearer {TOKEN}"}
                async with httpx.AsyncClient(base_url=url, headers=auth) as http:
                    # Gesture control is off by default: a mimed take-off moves nothing.
                    await loop.run_in_executor(
                        None, _publish_real_time, endpoint, "alice", take_off
                    )
                    assert service.gate.counters.get("disabled", 0) > 0
                    assert (await http.get("/drone")).json()["in_air"] is False
                    # Alice takes control, gestures on: the same mime now flies.
                    await http.post("/control/take", json={"user": "alice"}, headers=auth)
                    await http.post("/control/gestures", json={"enabled": True}, headers=auth)
                    # Bob is tracked too, but his mimes are ignored: one user has control.
                    bob = threading.Thread(target=_publish_real_time, args=(endpoint, "bob", land))
                    bob.start()
                    await loop.run_in_executor(
                        None, _publish_real_time, endpoint, "alice", take_off
                    )
                    await loop.run_in_executor(None, bob.join)
                    assert await poll_until_async(
                        lambda: (service.drone.state.relative_altitude_m or 0) > 2.5, 15
                    )

                    def took_off():
                        return any(c.intent.action == "take_off" for c in service.drone.commands)

                    # The climb has finished and is logged.
                    assert await poll_until_async(took_off, 15)
                    assert service.gate.counters.get("not controller", 0) > 0
                    assert [i["action"] for i in service.intents if i["source"] == "alice"] == [
                        "take_off"
                    ]
                    # Alice's stream stops while the drone flies: the stall gate holds it.
                    assert await poll_until_async(
                        lambda: any(
                            i["action"] == "hover" and i["source"] == "safety"
                            for i in service.intents
                        ),
                        5,
                    )
                    # A stop on Zenoh always works: gestures off, the drone holds.
                    with zenoh.open(make_config(connect=[endpoint])) as operator:
                        stop = operator.declare_publisher(keys.STOP)
                        assert wait_for_subscriber(stop, 10.0)
                        stop.put(b"")
                        assert await poll_until_async(
                            lambda: service.intents[-1]["action"] == "stop", 5
                        )
                    assert service.gate.enabled is False
                    # The stop is done (braked, holding) before the land is asked: a land
                    # asked at once preempts the stop's brake (a land outranks a stop), and
                    # the stop is then "superseded by land".
                    assert await poll_until_async(
                        lambda: any(c.intent.action == "stop" for c in service.drone.commands), 10
                    )
                    # Land now over REST; the log shows every command and its result.
                    await http.post("/control/land", headers=auth)

                    def landed():
                        commands = service.drone.commands
                        return bool(commands) and commands[-1].intent.action == "land"

                    assert await poll_until_async(landed, 30)
                    assert not service.drone.state.armed
                    commands = (await http.get("/commands")).json()["commands"]
                    results = {c["intent"]["action"]: c["result"] for c in commands}
                    assert results["take_off"] == "ok" and results["land"] == "ok", commands
                    # The stop's brake waits to see the vehicle at rest (issue 18); the land
                    # sent 0.1 s later takes over from it, and the log says so.
                    assert results["stop"] in ("ok", "superseded by land"), commands
                    metrics = (await http.get("/metrics")).json()
                    assert metrics["decision_to_intent_ms"]["count"] == 1

    asyncio.run(scenario())
