"""Who may fly, end to end: the service with a users file, real trackers, real sessions.

``tests/contract/test_session.py`` checks the access rules key by key; here the running
service (``serving``) enforces them on its own listening session, ``pantomime publish``
authenticates from its command line, and ``pantomime serve`` refuses to open Zenoh to the
network without credentials.
"""

from __future__ import annotations

import asyncio
import contextlib
import os
import subprocess
import sys

import pytest

zenoh = pytest.importorskip("zenoh")

from contract import keys  # noqa: E402
from contract.fitted import shipped_rejection  # noqa: E402
from contract.payload import encode_frame  # noqa: E402
from contract.session import Credentials, make_config  # noqa: E402
from recogniser.model import BehaviourModel  # noqa: E402
from recogniser.pipeline import fit_library  # noqa: E402
from recogniser.synthetic_flights import synthetic_behaviours  # noqa: E402
from service.main import serving  # noqa: E402
from service.settings import ServiceSettings  # noqa: E402
from service.testing import loopback_endpoint, poll_until_async  # noqa: E402

PASSWORDS = {"pantomime": "service-secret", "cam": "tracker-secret", "op": "operator-secret"}


@pytest.fixture(scope="module")
def model():
    pipeline, config = fit_library(synthetic_behaviours(40, random_state=0))
    return {
        "model": BehaviourModel.from_pipeline(pipeline).with_rejection(shipped_rejection()),
        "config": config,
    }


@pytest.fixture
def users_file(tmp_path):
    path = tmp_path / "users.txt"
    path.write_text("".join(f"{u}:{p}\n" for u, p in PASSWORDS.items()))
    return path


def _publish(endpoint: str, *extra: str, password: str | None = None):
    env = {k: v for k, v in os.environ.items() if k != "PANTOMIME_ZENOH_PASSWORD"}
    if password is not None:
        env["PANTOMIME_ZENOH_PASSWORD"] = password
    command = [sys.executable, "-m", "cli", "publish", "--scripted", "hover", "--speed", "0",
               "--mode", "client", "--connect", endpoint, "--wait", "2", *extra]  # fmt: skip
    return subprocess.run(command, capture_output=True, text=True, env=env, timeout=60)


def test_only_a_credentialed_tracker_reaches_the_service(model, users_file):
    async def scenario():
        endpoint = loopback_endpoint()
        settings = ServiceSettings(
            port=0,
            drone_url=None,
            zenoh_listen=[endpoint],
            zenoh_users_file=users_file,
            zenoh_services=["pantomime"],
            zenoh_trackers={"cam": ["alice"]},
        )
        async with serving(settings, **model) as (service, _):
            loop = asyncio.get_running_loop()
            refused = await loop.run_in_executor(None, _publish, endpoint)
            wrong = await loop.run_in_executor(
                None, lambda: _publish(endpoint, "--zenoh-user", "cam", password="guessed-pw")
            )
            good = await loop.run_in_executor(
                None, lambda: _publish(endpoint, "--zenoh-user", "cam", password=PASSWORDS["cam"])
            )
            # An operator's credentials are real, but an operator is not a tracker.
            operator = Credentials("op", PASSWORDS["op"])
            with zenoh.open(make_config("client", connect=[endpoint], credentials=operator)) as op:
                op.put(keys.joints("mallory"), encode_frame(0.0, [[0.0, 0.0, -2.0]] * 11))
                op.put(keys.behaviour("alice"), b'{"behaviour": "take_off"}')
                list(op.get(keys.behaviour("alice"), timeout=5.0))  # after its puts
            sent = int(good.stdout.split("sent ")[1].split()[0])
            assert await poll_until_async(lambda: service.hub.metrics.frames_in >= sent, 10)
            return service.hub, refused, wrong, good, sent

    hub, refused, wrong, good, sent = asyncio.run(scenario())
    for done in (refused, wrong):
        assert done.returncode == 2 and "no Zenoh session" in done.stderr, done.stderr
    assert good.returncode == 0, good.stderr
    assert hub.users() == ["alice"] and hub.metrics.frames_accepted == sent
    assert hub.metrics.frames_in == sent  # mallory's frame never arrived


def test_serve_refuses_to_open_zenoh_mavlink_or_rest_to_the_network_without_credentials(tmp_path):
    env = {
        **os.environ,
        "PANTOMIME_ZENOH_USER": "svc",
        "PANTOMIME_ZENOH_PASSWORD": "hunter2-hunter2",
    }
    cases = [
        (["--zenoh-listen", "tcp/0.0.0.0:7447"], "without Zenoh credentials"),
        (["--drone-url", "udpin://0.0.0.0:14540"], "vehicle_network_trusted"),
        (["--host", "0.0.0.0"], "without a token"),
    ]
    for flags, says in cases:
        done = subprocess.run(
            [sys.executable, "-m", "cli", "serve", *flags, "--library", str(tmp_path / "x")],
            capture_output=True, text=True, env=env, timeout=60,
        )  # fmt: skip
        assert done.returncode == 2, done.stderr
        assert says in done.stderr and "Traceback" not in done.stderr
        assert done.stderr.count("\n") == 1 and "hunter2" not in done.stderr


def test_settings_never_print_the_password(users_file):
    settings = ServiceSettings(
        zenoh_user="pantomime", zenoh_password="service-secret", zenoh_users_file=users_file
    )
    assert "service-secret" not in repr(settings) and "service-secret" not in str(settings)
    assert settings.zenoh_credentials() == Credentials("pantomime", "service-secret")
    assert settings.zenoh_policy().services == {"pantomime": ("*",)}  # its own user, everyone


TRACKER_PASSWORDS = {"alice-cam": "alice-tracker-pw", "bob-cam": "bob-tracker-pw"}


@pytest.mark.parametrize("through", ["peer", "router"])
def test_a_tracker_cannot_fly_another_users_drone(model, tmp_path, through):
    """Finding 1: with alice in control and gestures on, tracker ``bob-cam`` put a take-off
    mime on ``pantomime/alice/joints``: the service made a take-off "from alice" (the
    vehicle climbed to 2.2 m), in peer mode and through ``pantomime router``."""
    from contract.session import AccessPolicy
    from tracker.publish import publish_tracks
    from tracker.scripted_mime import scripted_session

    users = tmp_path / "users.txt"
    users.write_text("".join(f"{u}:{p}\n" for u, p in {**PASSWORDS, **TRACKER_PASSWORDS}.items()))
    trackers = {"alice-cam": ["alice"], "bob-cam": ["bob"]}
    endpoint = loopback_endpoint()
    track, _ = scripted_session(("take_off",), idle=(0.5, 0.6), random_state=2)

    def bob_mimes(at: str) -> int:
        creds = Credentials("bob-cam", TRACKER_PASSWORDS["bob-cam"])
        with zenoh.open(make_config("client", connect=[at], credentials=creds)) as session:
            return publish_tracks(session, "alice", [track], speed=0, wait_for_subscriber_s=5)

    async def scenario():
        values = dict(port=0, drone_url=None, gesture_control=True, zenoh_trackers=trackers)
        if through == "peer":
            settings = ServiceSettings(
                **values, zenoh_listen=[endpoint], zenoh_users_file=users,
                zenoh_services=["pantomime"],
            )  # fmt: skip
        else:
            settings = ServiceSettings(
                **values, zenoh_mode="client", zenoh_listen=[], zenoh_connect=[endpoint],
                zenoh_user="pantomime", zenoh_password=PASSWORDS["pantomime"],
            )  # fmt: skip
        policy = AccessPolicy(users, ["pantomime"], trackers)
        with contextlib.ExitStack() as stack:
            if through == "router":
                stack.enter_context(zenoh.open(make_config("router", [endpoint], policy=policy)))
            async with serving(settings, **model) as (service, _):
                service.gate.take_control("alice")
                await asyncio.get_running_loop().run_in_executor(None, bob_mimes, endpoint)
                await asyncio.sleep(0.5)
                return service.hub.metrics.frames_in, list(service.intents)

    frames_in, intents = asyncio.run(scenario())
    assert frames_in == 0  # not one of bob's frames reached the service
    assert not [i for i in intents if i["action"] == "take_off"]
