"""The operator's console in a real browser: headless Chromium (Debian's package) driven by
Playwright, against the real service, the simulator over MAVSDK and a scripted person
publishing over loopback Zenoh.

Each state the page is tested in is saved as a screenshot under ``out/console/`` (not
committed) for a person to look at. Skipped, with the reason, where no browser is installed
(``make browser`` installs it).
"""

from __future__ import annotations

import asyncio
import threading
import time
from pathlib import Path

import numpy as np
import pytest

zenoh = pytest.importorskip("zenoh")
pytest.importorskip("mavsdk")
pytest.importorskip(
    "playwright.async_api", reason="Playwright is not installed (make install installs it)"
)

from contract import keys  # noqa: E402
from contract.payload import encode_frame  # noqa: E402
from contract.session import make_config  # noqa: E402
from recogniser.joints import JOINTS  # noqa: E402
from service.main import serving  # noqa: E402
from service.settings import ServiceSettings  # noqa: E402
from service.testing import (  # noqa: E402
    chromium_executable,
    console_page,
    free_tcp_port,
    loopback_endpoint,
    poll_until_async,
)
from sim import SimSettings, running  # noqa: E402
from sim.testing import free_udp_port  # noqa: E402
from tracker.publish import publish_tracks  # noqa: E402
from tracker.scripted_mime import scripted_session  # noqa: E402

CHROMIUM = chromium_executable()
pytestmark = pytest.mark.skipif(
    CHROMIUM is None,
    reason="Chromium is not installed: run `make browser` (apt-get install chromium)",
)

TOKEN = "console-token-123"
READ_TOKEN = "console-reader-456"
SCREENSHOTS = Path(__file__).resolve().parents[2] / "out" / "console"
FAST = 4.0  # simulated seconds per wall second
VIEWPORT = (1440, 1000)

# Test instrumentation, not part of the page: the wall time at which each user's shown
# behaviour changed in the DOM.
WATCH_BEHAVIOUR = """
window.__shown = [];
const seen = {};
new MutationObserver(() => {
  for (const card of document.querySelectorAll("article.user")) {
    const shown = card.querySelector(".behaviour")?.dataset.behaviour;
    if (shown && seen[card.dataset.user] !== shown) {
      seen[card.dataset.user] = shown;
      window.__shown.push({user: card.dataset.user, behaviour: shown, at: Date.now() / 1000});
    }
  }
}).observe(document, {subtree: true, childList: true, attributes: true,
                      attributeFilter: ["data-behaviour"]});
"""

# How many pixels of a canvas something was drawn on (not transparent, not near-white).
INKED = """(selector) => {
  const canvas = document.querySelector(selector);
  const data = canvas.getContext("2d").getImageData(0, 0, canvas.width, canvas.height).data;
  let n = 0;
  for (let i = 0; i < data.length; i += 4) {
    if (data[i + 3] > 0 && (data[i] < 200 || data[i + 1] < 200 || data[i + 2] < 200)) n++;
  }
  return n;
}"""


def _settings(endpoint: str, **extra) -> ServiceSettings:
    values = {"port": 0, "token": TOKEN, "drone_url": None, "zenoh_listen": [endpoint]}
    return ServiceSettings(**{**values, **extra})


def console(url: str, tmp_path: Path, token: str = TOKEN):
    """A fresh headless Chromium on the console, ``token`` typed in; yields the page and
    its console errors."""
    return console_page(url, tmp_path / "chromium-profile", VIEWPORT, WATCH_BEHAVIOUR, token)


async def screenshot(page, name: str) -> Path:
    SCREENSHOTS.mkdir(parents=True, exist_ok=True)
    path = SCREENSHOTS / f"{name}.png"
    await page.screenshot(path=str(path), full_page=True)
    return path


def _publish(endpoint: str, user: str, track, speed: float = 1.0) -> None:
    """A tracker: the scripted person's frames on Zenoh, in real time (speed 1)."""
    with zenoh.open(make_config(connect=[endpoint])) as session:
        publish_tracks(session, user, [track], speed=speed, wait_for_subscriber_s=10.0)


def _start_person(endpoint: str, user: str, track, speed: float = 1.0) -> threading.Thread:
    person = threading.Thread(target=_publish, args=(endpoint, user, track, speed), daemon=True)
    person.start()
    return person


async def _decided(events: asyncio.Queue, behaviour: str, timeout: float) -> float:
    """Wall time at which the service published the decision that made ``behaviour``
    current (read from the service's own live stream, as the page's is)."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        try:
            event = await asyncio.wait_for(events.get(), timeout=deadline - time.monotonic())
        except TimeoutError:
            break
        if event["type"] == "decision" and event["changed"] and event["behaviour"] == behaviour:
            return time.time()
    raise AssertionError(f"the service never decided {behaviour} within {timeout} s")


def test_a_flight_from_the_console_mime_stop_and_land(model, tmp_path):
    """The page follows a mimed take-off within a second, its buttons give control, Space
    stops (and holds) even with a control button focused, LAND lands, a stop during the
    landing does not cancel it; no console error throughout."""
    endpoint = loopback_endpoint()
    # Idle long enough for the operator to give control before the stroke starts.
    track, segments = scripted_session(("take_off",), idle=(4.0, 4.5), random_state=2)

    async def scenario():
        with running(
            SimSettings(base_port=free_udp_port(), speed=FAST, estimator_ready_s=0.5)
        ) as sim:
            # The user 8 m north: a take-off beside them is refused (the safety distance).
            settings = _settings(
                endpoint, drone_url=sim.connection_urls[0], user_position_ned=(8.0, 0.0, 0.0)
            )
            async with (
                serving(settings, **model) as (service, url),
                console(url, tmp_path) as (page, errors),
            ):
                assert await service.drone.wait_connected(20.0)
                await page.wait_for_selector("#d-link[data-state=ok]")
                events = service.listen()
                person = _start_person(endpoint, "alice", track)
                await page.wait_for_selector("article[data-user=alice]")
                await page.fill("#token", TOKEN)
                await page.select_option("#user-select", "alice")
                await page.click("#take")
                await page.wait_for_selector("article[data-user=alice] .controller:not([hidden])")
                await page.click("#gestures")
                await page.wait_for_selector("#gestures[data-on=true]")
                assert service.gate.controller == "alice" and service.gate.enabled

                decided = await _decided(events, "take_off", timeout=15.0)
                alice = "article[data-user=alice]"
                await page.wait_for_selector(f"{alice} .behaviour[data-behaviour=take_off]")
                shown = await page.evaluate("window.__shown")
                at = [s["at"] for s in shown if s["behaviour"] == "take_off"]
                assert at and at[0] - decided < 1.0, (decided, shown)
                # What the recogniser sees: the right hand isolated, the skeleton drawn.
                assert "right hand" in await page.inner_text(f"{alice} .hand")
                assert "tracked" in await page.inner_text(f"{alice} .tracking")
                for canvas in ("front", "top", "probabilities"):
                    assert await page.evaluate(INKED, f"{alice} canvas.{canvas}") > 200, canvas
                await screenshot(page, "mime")

                # The drone climbs; the page follows it.
                assert await poll_until_async(
                    lambda: any(
                        c.intent.action == "take_off" and c.result == "ok"
                        for c in service.drone.commands
                    ),
                    30,
                )
                await page.wait_for_function(
                    "() => parseFloat(document.querySelector('#d-height').textContent) > 2.5"
                )
                assert await page.evaluate(INKED, "#map") > 1000
                await asyncio.get_running_loop().run_in_executor(None, person.join)

                # Space stops, even with the gestures button focused (it must not press it).
                await page.focus("#gestures")
                await page.keyboard.press(" ")
                assert await poll_until_async(
                    lambda: bool(service.intents) and service.intents[-1]["action"] == "stop", 5
                )
                assert not service.gate.enabled
                assert await poll_until_async(
                    lambda: service.drone.commands[-1].intent.action == "stop", 10
                )
                assert service.drone.commands[-1].result == "ok"
                assert service.drone.state.in_air  # stop holds; it does not land
                await page.wait_for_selector("#gestures[data-on=false]")
                await page.wait_for_selector("#notice[data-kind=stop]")
                await page.wait_for_selector("#commands td.result[data-kind=ok] >> text=ok")
                await screenshot(page, "stopped")

                # LAND lands; Escape during the landing stops nothing: the land goes on.
                await page.click("#land")
                assert await poll_until_async(lambda: service.drone.running is not None, 5)
                assert service.drone.running.action == "land"
                await page.keyboard.press("Escape")
                assert await poll_until_async(
                    lambda: any(
                        c.result.startswith("superseded: a land") for c in service.drone.commands
                    ),
                    5,
                )
                assert await poll_until_async(
                    lambda: service.drone.commands[-1].intent.action == "land", 30
                )
                assert service.drone.commands[-1].result == "ok"
                assert not service.drone.state.armed
                await page.wait_for_selector("#d-air >> text=on the ground")
                await page.wait_for_selector("#d-armed >> text=disarmed")
                await screenshot(page, "landed")
                stops = [i for i in service.intents if i["action"] == "stop"]
                assert len(stops) == 2 and all(i["source"] == "console" for i in stops)
                assert not errors, errors
        assert segments  # the mime was scripted

    asyncio.run(scenario())


def test_control_without_the_token_is_refused_and_the_page_says_so(model, tmp_path):
    endpoint = loopback_endpoint()
    track, _ = scripted_session(("hover",), idle=(0.5, 0.6), random_state=4)

    async def scenario():
        async with (
            serving(_settings(endpoint, read_token=READ_TOKEN), **model) as (service, url),
            console(url, tmp_path, READ_TOKEN) as (page, _),  # enough to watch, not to control
        ):
            person = _start_person(endpoint, "bob", track, speed=0.0)
            await page.wait_for_selector("article[data-user=bob]")
            notice = page.locator("#notice")
            for button in ("#take", "#gestures", "#land", "#release"):
                await page.click(button)
                await page.wait_for_selector("#notice[data-kind=error]")
                assert "HTTP 401" in await notice.inner_text(), button
                await page.evaluate("document.querySelector('#notice').dataset.kind = 'info'")
            assert service.gate.controller is None and not service.gate.enabled
            assert not service.intents  # nothing was asked of the drone
            await page.fill("#token", "not-the-token")
            await page.click("#take")
            await page.wait_for_selector("#notice[data-kind=error]")
            assert "wrong bearer token" in await notice.inner_text()
            assert service.gate.controller is None
            await screenshot(page, "refused")
            # STOP needs no token (the typed one is wrong): it is sent and the service stops.
            await page.click("#stop")
            await page.wait_for_selector("#notice[data-kind=stop]")
            assert [(i["action"], i["source"]) for i in service.intents] == [("stop", "console")]
            # The right token: control is given.
            await page.fill("#token", TOKEN)
            await page.click("#take")
            await page.wait_for_selector("#notice[data-kind=ok]")
            assert service.gate.controller == "bob"
            await asyncio.get_running_loop().run_in_executor(None, person.join)

    asyncio.run(scenario())


def test_the_trackers_annotated_frame_is_shown(model, tmp_path):
    import cv2

    endpoint = loopback_endpoint()
    image = np.full((240, 320, 3), 255, np.uint8)
    cv2.rectangle(image, (40, 40), (280, 200), (0, 0, 200), 6)
    cv2.putText(image, "annotated", (70, 130), cv2.FONT_HERSHEY_SIMPLEX, 1.2, (0, 0, 0), 2)
    ok, jpeg = cv2.imencode(".jpg", image)
    assert ok

    async def scenario():
        async with (
            serving(_settings(endpoint), **model) as (service, url),
            console(url, tmp_path) as (page, errors),
        ):
            with zenoh.open(make_config(connect=[endpoint])) as tracker:
                view = tracker.declare_publisher(keys.view("carol"))
                assert await poll_until_async(lambda: view.matching_status.matching, 10)
                # carol is tracked (views of people not tracked are not kept)
                tracker.put(keys.joints("carol"), encode_frame(0.0, np.zeros((len(JOINTS), 3))))
                assert await poll_until_async(lambda: service.hub.users() == ["carol"], 10)
                view.put(b"not a jpeg")
                view.put(jpeg.tobytes())
                frame = "article[data-user=carol] .camera:not([hidden]) img"
                await page.wait_for_selector(frame)
                await page.wait_for_function(
                    f"() => document.querySelector('{frame}').naturalWidth === 320"
                )
            assert service.views_dropped == 1
            await screenshot(page, "annotated-frame")
            assert not errors, errors

    asyncio.run(scenario())


def test_the_page_reconnects_after_the_service_restarts(model, tmp_path):
    endpoint = loopback_endpoint()
    settings = _settings(endpoint, port=free_tcp_port())
    track, _ = scripted_session(("hover",), idle=(0.5, 0.6), random_state=5)

    async def scenario():
        first = serving(settings, **model)  # the page outlives it: entered and left by hand
        _, url = await first.__aenter__()
        async with console(url, tmp_path) as (page, _):
            await page.wait_for_selector("#link[data-state=live]")
            await first.__aexit__(None, None, None)
            await page.wait_for_selector("#link[data-state=reconnecting]", timeout=10_000)
            await screenshot(page, "reconnecting")
            async with serving(settings, **model) as (_, again):
                assert again == url
                await page.wait_for_function("() => window.pantomimeConsole.hellos >= 2")
                await page.wait_for_selector("#link[data-state=live]")
                person = _start_person(endpoint, "dave", track, speed=0.0)
                await page.wait_for_selector("article[data-user=dave]")
                await asyncio.get_running_loop().run_in_executor(None, person.join)

    asyncio.run(scenario())


def test_the_page_tells_the_truth_of_a_flight(model, tmp_path):
    """What a PX4 flight showed wrong (issue 18): a circle refused "too close to the user"
    only in the grey counter line while the card said "last recognised: circle" and the log
    had no circle; "no command running" and POSCTL while the drone orbited; a status text
    ("Takeoff detected") kept for the whole flight; "tracked (11/11 joints)" again once the
    service forgot the stream; the console's STOP logged as "rest"."""
    from service.types import Intent

    endpoint = loopback_endpoint()
    track, _ = scripted_session(("circle",), idle=(1.0, 1.2), random_state=1)

    async def scenario():
        with running(
            SimSettings(
                base_port=free_udp_port(), speed=FAST, estimator_ready_s=0.5, start_height=3.0
            )
        ) as sim:
            # The user at home (the default), the drone above them: a circle is refused.
            settings = _settings(endpoint, drone_url=sim.connection_urls[0], gesture_control=True)
            async with (
                serving(settings, **model) as (service, url),
                console(url, tmp_path) as (page, errors),
            ):
                assert await service.drone.wait_connected(20.0)
                await page.wait_for_selector("#d-link[data-state=ok]")
                service.gate.take_control("erin")
                person = _start_person(endpoint, "erin", track)
                erin = "article[data-user=erin]"
                await page.wait_for_selector(f"{erin} .last[data-kind=refused]", timeout=30_000)
                card = await page.inner_text(f"{erin} .last")
                assert card.startswith("circle") and "refused: the orbit would pass" in card, card
                refused = page.locator("#commands td.result[data-kind=refused]")
                assert "nearer than the safety distance (2 m)" in await refused.first.inner_text()
                await screenshot(page, "refused-circle")
                # The operator orbits it from the service (past the gate): ORBIT, running.
                service.request(Intent("circle", "operator", reason="an orbit", radius_m=2.0))
                await page.wait_for_selector("#d-mode[data-state=warn] >> text=ORBIT")
                assert "circle (from operator): orbiting" in await page.inner_text("#d-activity")
                sim.call(lambda: sim.vehicles[0].autopilot.say("Test notice"))
                await page.wait_for_selector("#d-activity >> text=Test notice")
                await screenshot(page, "orbiting")
                # STOP from the page: logged as the console's, and it holds.
                await page.click("#stop")
                assert await poll_until_async(
                    lambda: (
                        service.drone.commands
                        and service.drone.commands[-1].intent.action == "stop"
                    ),
                    20,
                )
                assert service.drone.commands[-1].intent.source == "console"
                await asyncio.get_running_loop().run_in_executor(None, person.join)
                # The last frame came; 10 s later the service forgets the stream. The page
                # still says stalled, and the autopilot's 15 s old news is gone.
                assert await poll_until_async(lambda: "erin" not in service.hub.users(), 20)
                await page.wait_for_timeout(4_000)
                pill = await page.inner_text(f"{erin} .tracking")
                assert pill.startswith("stalled: no frame for 1"), pill
                await page.wait_for_function(  # shown for 15 s (NEWS_S), then dropped
                    "() => !document.querySelector('#d-activity').textContent"
                    ".includes('Test notice')",
                    timeout=20_000,
                )
                assert "ORBIT" not in await page.inner_text("#d-mode")
                await screenshot(page, "forgotten")
                assert not errors, errors

    asyncio.run(scenario())


def test_without_a_token_the_page_shows_nothing_until_one_is_typed(model, tmp_path):
    """Finding 7: people's skeletons and camera views were served to anyone. The page now
    reads with the token typed into it, and says it is locked until then."""
    endpoint = loopback_endpoint()
    track, _ = scripted_session(("hover",), idle=(0.5, 0.6), random_state=4)

    async def scenario():
        async with (
            serving(_settings(endpoint, read_token=READ_TOKEN), **model) as (_, url),
            console_page(url, tmp_path / "profile", VIEWPORT, wait_for_hello=False) as (page, _),
        ):
            person = _start_person(endpoint, "erin", track, speed=0.0)
            await page.wait_for_selector("#link[data-state=locked]")
            await asyncio.get_running_loop().run_in_executor(None, person.join)
            assert await page.evaluate("window.pantomimeConsole.hellos") == 0
            assert await page.locator("article[data-user=erin]").count() == 0
            await screenshot(page, "locked")
            await page.fill("#token", READ_TOKEN)
            await page.wait_for_selector("#link[data-state=live]")
            await page.wait_for_selector("article[data-user=erin]")  # from the hello

    asyncio.run(scenario())
