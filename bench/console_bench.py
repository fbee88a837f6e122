"""What the operator's console receives: events per second by type, in a real browser.

The whole product as ``make demo`` runs it (the simulator at 1x over MAVSDK, the service,
a scripted person miming take-off, hover and land in real time over loopback Zenoh, with
gesture control on) and the console open in headless Chromium (Debian's package, driven by
Playwright). While every person mimes, the page counts the events its EventSource
handed it, by type (``window.pantomimeConsole.totals``, the counters its footer shows), and
a second listener inside the service counts what the service published: the difference is
what a full queue dropped. A stand-in tracker also puts a 640x480 annotated JPEG 15 times
a second for the first person (the service passes notices on at most 10 a second).
``status`` events carry the service's wall time, so the page also gives the delay from the
service to the page's handler (same machine, same clock).
Measured with one person, then with three (two bystanders miming as well).

Run: ``python -m bench.console_bench [--quick]`` (about 1.5 minutes; quick: one person).
"""

from __future__ import annotations

import asyncio
import tempfile
import threading
import time
from collections import Counter

import numpy as np

COMMAND = "python -m bench.console_bench"
TYPES = ("decision", "skeleton", "status", "refusal", "intent", "command", "view")
# The page's counters: events by type, and annotated frames loaded and shown.
TOTALS = "({...window.pantomimeConsole.totals, shown: window.pantomimeConsole.viewsShown})"


VIEW_PUT_HZ = 15.0  # a tracker's annotated frames (the service passes on 10 a second)


def _camera(endpoint: str, user: str, done: threading.Event) -> None:
    """A tracker's annotated frames: a 640x480 JPEG, VIEW_PUT_HZ times a second."""
    import cv2
    import zenoh

    from contract import keys
    from contract.session import make_config

    image = np.full((480, 640, 3), 90, np.uint8)
    with zenoh.open(make_config(connect=[endpoint])) as session:
        publisher = session.declare_publisher(keys.view(user))
        n = 0
        while not done.is_set():
            cv2.putText(image, f"{n}", (40, 240), cv2.FONT_HERSHEY_SIMPLEX, 3, (255,) * 3, 4)
            publisher.put(cv2.imencode(".jpg", image)[1].tobytes())
            n += 1
            time.sleep(1.0 / VIEW_PUT_HZ)


def _person(endpoint: str, user: str, track) -> None:
    import zenoh

    from contract.session import make_config
    from tracker.publish import publish_tracks

    with zenoh.open(make_config(connect=[endpoint])) as session:
        publish_tracks(session, user, [track], wait_for_subscriber_s=10.0)


async def _count(queue: asyncio.Queue, counts: Counter, stop: asyncio.Event) -> None:
    while not stop.is_set():
        try:
            event = await asyncio.wait_for(queue.get(), 0.2)
        except TimeoutError:
            continue
        if event is not None:
            counts[event["type"]] += 1


async def _session(users: int, model, config) -> dict:
    from service.main import serving
    from service.settings import ServiceSettings
    from service.testing import console_page, loopback_endpoint
    from sim import SimSettings, running
    from sim.testing import free_udp_port
    from tracker.scripted_mime import scripted_session

    endpoint = loopback_endpoint()
    tracks = [
        scripted_session(("take_off", "hover", "land"), idle=(3.0, 4.0), random_state=seed)[0]
        for seed in range(1, users + 1)
    ]
    with running(SimSettings(base_port=free_udp_port(), speed=1.0)) as sim:
        settings = ServiceSettings(
            port=0,
            drone_url=sim.connection_urls[0],
            zenoh_listen=[endpoint],
            gesture_control=True,
            user_position_ned=(8.0, 0.0, 0.0),  # not beside the take-off (the safety distance)
        )
        async with serving(settings, model=model, config=config) as (service, url):
            await service.drone.wait_connected(30.0)
            service.gate.take_control("user1")
            with tempfile.TemporaryDirectory() as profile:
                async with console_page(url, profile) as (page, errors):
                    sent: Counter = Counter()
                    stop = asyncio.Event()
                    counter = asyncio.create_task(_count(service.listen(), sent, stop))
                    people = [
                        threading.Thread(target=_person, args=(endpoint, f"user{i + 1}", track))
                        for i, track in enumerate(tracks)
                    ]
                    for person in people:
                        person.start()
                    done = threading.Event()
                    camera = threading.Thread(target=_camera, args=(endpoint, "user1", done))
                    camera.start()
                    await page.wait_for_function(
                        f"() => document.querySelectorAll('article.user').length >= {users}"
                    )
                    await asyncio.sleep(1.0)  # every stream running
                    sent.clear()
                    before = await page.evaluate(TOTALS)
                    t0 = time.monotonic()
                    while all(p.is_alive() for p in people):  # while everyone mimes
                        await asyncio.sleep(0.1)
                    after = await page.evaluate(TOTALS)
                    seconds = time.monotonic() - t0
                    stop.set()
                    await counter
                    lags = await page.evaluate("window.pantomimeConsole.lags")
                    done.set()
                    camera.join()
                    for person in people:
                        await asyncio.get_running_loop().run_in_executor(None, person.join)
    received = {t: (after[t] - before[t]) / seconds for t in TYPES}
    published = {t: sent[t] / seconds for t in TYPES}
    return {
        "received": received,
        "published": published,
        "seconds": seconds,
        "lags_ms": np.array(lags) * 1e3,
        "shown": (after["shown"] - before["shown"]) / seconds,
        "errors": errors,
    }


def measure(quick: bool = False) -> list[dict]:
    from service.library import train

    model, config = train()
    rows = []
    for users in (1,) if quick else (1, 3):
        result = asyncio.run(_session(users, model, config))
        who = "1 person" if users == 1 else f"{users} people"
        for kind in TYPES:
            got, sent = result["received"][kind], result["published"][kind]
            rows.append(
                {
                    "quantity": f"console, {who} miming: `{kind}` events the page received "
                    f"(the service sent {sent:.1f}/s)",
                    "value": f"{got:.1f}",
                    "unit": "events/s",
                    "command": COMMAND,
                }
            )
        total = sum(result["received"].values())
        lags = result["lags_ms"]
        rows += [
            {
                "quantity": f"console, {who} miming: all events the page received "
                f"(over {result['seconds']:.0f} s)",
                "value": f"{total:.1f}",
                "unit": "events/s",
                "command": COMMAND,
            },
            {
                "quantity": f"console, {who} miming: service -> page handler delay of status "
                "events, median / p95",
                "value": f"{np.median(lags):.1f} / {np.percentile(lags, 95):.1f}",
                "unit": "ms",
                "command": COMMAND,
            },
            {
                "quantity": f"console, {who} miming: annotated frames the page loaded and showed "
                f"(a 640x480 JPEG put {VIEW_PUT_HZ:g} times a second)",
                "value": f"{result['shown']:.1f}",
                "unit": "frames/s",
                "command": COMMAND,
            },
            {
                "quantity": f"console, {who} miming: console errors in the page",
                "value": len(result["errors"]),
                "unit": "",
                "command": COMMAND,
            },
        ]
    return rows


if __name__ == "__main__":
    from bench import script

    raise SystemExit(script(measure, __doc__))
