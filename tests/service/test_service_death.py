"""A drone that stops when the service dies (issue 19, finding 10), measured on the simulator
with ``pantomime serve`` as a real process.

Before: SIGKILL or SIGTERM during a summon at 4.5 m/s, the vehicle flew on to the summon
target (48 m) and held there; SIGTERM exited in 0.62 s without a brake; a 10 s link cut
during a summon, the vehicle finished the summon. Now the service sets the autopilot's
link-loss failsafe at connect (land once it has not heard the service for 5 s, without
PX4's Hold first), and on SIGTERM it brakes before it exits.

Each scenario flies the simulated vehicle north at 4.5 m/s towards a point 60 m away (a
summon under way; the simulator is told directly, the service only watches), then does
its harm, and follows the vehicle on the simulator's own state.
"""

from __future__ import annotations

import math
import os
import signal
import subprocess
import sys
import time

import pytest

from service.testing import free_tcp_port, poll_until
from sim import SimSettings, running
from sim.testing import free_udp_port

TARGET_N = 60.0
SPEED = 4.5


def _serve(port: int, log) -> subprocess.Popen:
    env = {**os.environ, "PANTOMIME_ZENOH_LISTEN": "[]"}
    argv = [sys.executable, "-m", "cli", "serve", "--port", str(free_tcp_port()),
            "--drone-url", f"udpin://127.0.0.1:{port}"]  # fmt: skip
    return subprocess.Popen(argv, env=env, stdout=log, stderr=subprocess.STDOUT, text=True)


def _flying_north(sim) -> None:
    vehicle = sim.vehicles[0]
    sim.call(lambda: vehicle.place_in_air(0.0, 0.0, 5.0))
    sim.call(lambda: vehicle.autopilot.reposition(TARGET_N, 0.0, -5.0, SPEED))
    assert poll_until(lambda: vehicle.state.velocity[0] > SPEED - 0.5, 20)


def _speed(sim) -> float:
    return math.hypot(*sim.vehicles[0].state.velocity[:2])


def _follow(sim, seconds: float) -> list[tuple[float, float, float, str]]:
    """(wall s, north m, speed m/s, mode) every 0.1 s for ``seconds``."""
    t0, samples = time.monotonic(), []
    while time.monotonic() - t0 < seconds:
        state = sim.vehicles[0].state
        samples.append((time.monotonic() - t0, state.position[0], _speed(sim),
                        sim.vehicles[0].autopilot.mode.name))  # fmt: skip
        time.sleep(0.1)
    return samples


@pytest.fixture
def world(tmp_path):
    port = free_udp_port()
    with running(SimSettings(base_port=port, speed=1.0, estimator_ready_s=0.5)) as sim:
        log = (tmp_path / "service.log").open("w")
        service = _serve(port, log)
        try:
            config = lambda: sim.vehicles[0].autopilot.config  # noqa: E731
            assert poll_until(lambda: config().gcs_loss_action == "land", 60), (
                tmp_path / "service.log"
            ).read_text()[-2000:]
            assert config().gcs_loss_timeout_s == 5.0
            yield sim, service, tmp_path / "service.log"
        finally:
            if service.poll() is None:
                service.kill()
            service.wait(10)
            log.close()


def _first(samples, predicate) -> tuple[float, float, float, str] | None:
    return next((s for s in samples if predicate(s)), None)


def test_sigterm_brakes_before_the_service_exits(world):
    sim, service, log = world
    _flying_north(sim)
    at_signal = sim.vehicles[0].state.position[0]
    service.send_signal(signal.SIGTERM)
    samples = _follow(sim, 8.0)
    assert service.wait(15) == 0
    still = _first(samples, lambda s: s[2] < 0.3)
    print(f"SIGTERM at {at_signal:.1f} m north: still {still}")
    # Braked in seconds, not the link-loss failsafe's 5 + 5 (SIGKILL: still after 8-10 s,
    # 35 m on). The brake is Hold entered afresh, PX4's own (issue 18), and the simulator
    # brakes as PX4 SITL does: from 4.5 m/s at rest 4.4 s and 5.3 m after the signal here;
    # PX4 SITL from 4 m/s, 5.2-6.7 s and 6.1-6.2 m after the brake (docs/safety.md).
    assert still is not None and still[0] < 6.5, samples[-5:]
    assert still[1] - at_signal < 12.0 and still[1] < TARGET_N - 30
    assert "stopping: ok" in log.read_text()


def test_sigkill_lands_the_vehicle_after_the_link_loss_time(world):
    """No Hold first (COM_FAIL_ACT_T = 0): PX4's Hold does not stop a goto under way."""
    sim, service, _ = world
    _flying_north(sim)
    at_kill = sim.vehicles[0].state.position[0]
    service.kill()
    samples = _follow(sim, 12.0)
    land = _first(samples, lambda s: s[3] == "LAND")
    still = _first(samples, lambda s: s[0] > 1.0 and s[2] < 0.3)
    print(f"SIGKILL at {at_kill:.1f} m north: landing {land}, still {still}")
    # PX4: the station counts 2.5 s after its last heartbeat (1 Hz), then COM_DL_LOSS_T 5 s
    assert land is not None and 6.5 <= land[0] < 9.5, samples[::10]
    assert still is not None and still[0] - land[0] < 3.0
    assert still[1] < TARGET_N - 10  # never reached the target


def test_a_link_cut_of_ten_seconds_lands_the_vehicle_and_it_goes_on_landing(world):
    sim, _, _ = world
    _flying_north(sim)
    at_cut = sim.vehicles[0].state.position[0]
    sim.links[0].cut = True
    samples = _follow(sim, 10.0)
    sim.links[0].cut = False
    samples += [(10.0 + t, n, v, m) for t, n, v, m in _follow(sim, 3.0)]
    land = _first(samples, lambda s: s[3] == "LAND")
    still = _first(samples, lambda s: s[0] > 1.0 and s[2] < 0.3)
    print(f"link cut at {at_cut:.1f} m north: landing {land}, still {still}")
    assert land is not None and 6.5 <= land[0] < 9.5
    assert still is not None and max(s[1] for s in samples) < TARGET_N - 10
    assert samples[-1][3] == "LAND"  # the landing the failsafe began goes on, link back
