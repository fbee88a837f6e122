"""Issue 19, finding 10: what the vehicle does when the service dies or its link is cut, on
PX4 SITL and on the simulator, measured the same way.

The service (:class:`service.runtime.Service`, in a child process of this one, exactly as
``pantomime serve`` runs it: it sets the autopilot's link-loss failsafe at connect and
brakes on SIGTERM) takes off to 3 m and summons the vehicle 48 m north. Two seconds into
the summon this process does the harm:

* ``sigterm``: SIGTERM to the service (it brakes, then exits);
* ``sigkill``: SIGKILL to the service (nothing more from it);
* ``cut``: the link cut for 10 s (``tc`` holds back every UDP datagram to or from the
  service's port 14540 on loopback, :func:`_cut`; needs root), then restored, the service
  alive throughout.

It watches the vehicle without being a ground station: PX4's GCS link on UDP 14550 (it
only listens), or the simulator's telemetry as a silent peer (it never sends a heartbeat).
Reported: seconds after the harm until slower than 0.3 m/s and how far on, when the
vehicle entered LAND (PX4 custom mode 4/6), whether it reached the summon target, and the
failsafe texts it sent.

Run, in a network namespace with only loopback (PX4 already running there for ``px4``;
``docs/px4-sitl.md``)::

    ip netns exec px4ns19 .venv/bin/python -m bench.service_death_bench --vehicle px4 \\
        --scenario sigkill
    ip netns exec px4ns19 .venv/bin/python -m bench.service_death_bench --vehicle sim \\
        --scenario sigkill
"""

from __future__ import annotations

import argparse
import asyncio
import json
import math
import os
import signal
import socket
import subprocess
import sys
import threading
import time

from pymavlink.dialects.v20 import common as mavlink

COMMAND = "python -m bench.service_death_bench"
SERVICE_PORT = 14540
SUMMON_M = 48.0
WATCH_S = 30.0
LAND = (4, 6)


# -- the service (child process) -------------------------------------------------------------


async def _child(url: str) -> None:
    from service.main import serving
    from service.settings import ServiceSettings
    from service.testing import free_tcp_port
    from service.types import Intent

    settings = ServiceSettings(port=free_tcp_port(), zenoh_listen=[], drone_url=url)
    stop = asyncio.Event()
    loop = asyncio.get_running_loop()
    loop.add_signal_handler(signal.SIGTERM, stop.set)
    async with serving(settings) as (service, _):
        drone = service.drone
        assert drone is not None

        async def until(predicate, timeout: float) -> None:
            deadline = time.monotonic() + timeout
            while not predicate():
                if time.monotonic() > deadline:
                    raise TimeoutError
                await asyncio.sleep(0.05)

        await until(lambda: drone.state.connected and drone.state.health_ok, 120)
        await until(lambda: "after" in drone.state.link_loss_failsafe, 30)
        await until(lambda: drone.state.field_ned is not None, 30)
        print("FAILSAFE", drone.state.link_loss_failsafe, flush=True)
        service.request(Intent("take_off", "bench", height_m=3.0))
        await until(lambda: drone.running is None and drone.state.in_air, 60)
        await asyncio.sleep(1.0)
        here = drone.state.field_ned
        assert here is not None
        target = (here[0] + SUMMON_M, here[1], here[2])
        service.request(Intent("summon", "bench", target_ned=target))
        await asyncio.sleep(2.0)
        print("READY", json.dumps({"target": target, "here": drone.state.field_ned}), flush=True)
        await stop.wait()
        print("STOPPING", await service.brake_before_exit(), flush=True)


# -- watching the vehicle ---------------------------------------------------------------------


class Watcher:
    """The vehicle's position, speed, mode and texts, from a port it sends telemetry to."""

    def __init__(self, listen_port: int | None, sim_port: int | None):
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", listen_port or 0))
        self.sock.settimeout(0.1)
        self.sim_port = sim_port
        self.samples: list[tuple[float, float, float, float, tuple[int, int], bool]] = []
        self.texts: list[tuple[float, str]] = []
        self.mode, self.armed = (0, 0), False
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._mav = mavlink.MAVLink(None, srcSystem=250, srcComponent=1)
        self._thread.start()

    def close(self) -> None:
        self._stop.set()
        self._thread.join(2)
        self.sock.close()

    def _run(self) -> None:
        parser = mavlink.MAVLink(None)
        parser.robust_parsing = True
        poke = 0.0
        while not self._stop.is_set():
            if self.sim_port is not None and time.monotonic() > poke:
                poke = time.monotonic() + 2.0  # stay the simulator's peer (not a ground station)
                request = self._mav.param_request_read_encode(1, 1, b"NAV_DLL_ACT", -1)
                self.sock.sendto(request.pack(self._mav), ("127.0.0.1", self.sim_port))
            try:
                data, _ = self.sock.recvfrom(65535)
            except (TimeoutError, OSError):
                continue
            now = time.monotonic()
            for msg in parser.parse_buffer(data) or []:
                kind = msg.get_type()
                if kind == "HEARTBEAT" and msg.get_srcComponent() == 1:
                    self.mode = ((msg.custom_mode >> 16) & 0xFF, (msg.custom_mode >> 24) & 0xFF)
                    self.armed = bool(msg.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED)
                elif kind == "GLOBAL_POSITION_INT":
                    north = msg.lat / 1e7 * 111_132.0
                    speed = math.hypot(msg.vx, msg.vy) / 100.0
                    self.samples.append(
                        (now, north, msg.relative_alt / 1000.0, speed, self.mode, self.armed)
                    )
                elif kind == "STATUSTEXT":
                    self.texts.append((now, msg.text))


def _cut(on: bool) -> None:
    """Cut (or restore) UDP to and from the service's port on loopback: ``tc`` sends it to an
    HTB class of 8 bit/s with a one-datagram queue (this kernel has no drop action or netem):
    at most one datagram each way gets through, the rest are dropped."""
    tc = ["tc"]
    if not on:
        subprocess.run([*tc, "qdisc", "del", "dev", "lo", "root"], check=False,
                       stderr=subprocess.DEVNULL)  # fmt: skip
        return
    for command in (
        "qdisc add dev lo root handle 1: htb default 20",
        "class add dev lo parent 1: classid 1:10 htb rate 8bit ceil 8bit burst 1 cburst 1",
        "class add dev lo parent 1: classid 1:20 htb rate 10gbit",
        "qdisc add dev lo parent 1:10 handle 10: pfifo limit 1",
        f"filter add dev lo parent 1: protocol ip prio 1 u32 match ip dport {SERVICE_PORT} "
        "0xffff flowid 1:10",
        f"filter add dev lo parent 1: protocol ip prio 1 u32 match ip sport {SERVICE_PORT} "
        "0xffff flowid 1:10",
    ):
        subprocess.run([*tc, *command.split()], check=True, stderr=subprocess.DEVNULL)


def run(vehicle: str, scenario: str, px4_log: str | None = None) -> dict:
    sim = None
    sim_port = None
    if vehicle == "sim":
        sim_port = _free_udp()
        sim = subprocess.Popen(
            [sys.executable, "-m", "cli", "sim", "run", "--base-port", str(SERVICE_PORT),
             "--bind-base-port", str(sim_port)],
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
        )  # fmt: skip
    watcher = Watcher(14550 if vehicle == "px4" else None, sim_port)
    child = subprocess.Popen(
        [sys.executable, "-m", "bench.service_death_bench", "--child",
         f"udpin://127.0.0.1:{SERVICE_PORT}"],
        stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True,
    )  # fmt: skip
    assert child.stdout is not None
    result: dict = {"vehicle": vehicle, "scenario": scenario}
    try:
        for line in child.stdout:
            if line.startswith("FAILSAFE"):
                result["failsafe set"] = line.split(" ", 1)[1].strip()
            if line.startswith("READY"):
                result.update(json.loads(line.split(" ", 1)[1]))
                break
        else:
            raise RuntimeError("the service ended before the summon")
        t0 = time.monotonic()
        start_north = watcher.samples[-1][1]
        log_at = os.path.getsize(px4_log) if px4_log else 0
        if scenario == "sigterm":
            child.send_signal(signal.SIGTERM)
        elif scenario == "sigkill":
            child.kill()
        else:
            _cut(True)
        while time.monotonic() - t0 < WATCH_S:
            if scenario == "cut" and time.monotonic() - t0 > 10.0:
                _cut(False)
            time.sleep(0.1)
        if scenario == "sigterm":
            out, _ = child.communicate(timeout=20)
            result["service said"] = next(
                (x for x in out.splitlines() if x.startswith("STOPPING")), ""
            )
            result["service exit code"] = child.returncode
    finally:
        _cut(False)
        if child.poll() is None:
            child.kill()
        child.wait(10)
        watcher.close()
        if sim is not None:
            sim.send_signal(signal.SIGINT)
            sim.wait(20)
    after = [(t - t0, n - start_north, h, v, m, a) for t, n, h, v, m, a in watcher.samples
             if t >= t0]  # fmt: skip
    moving = [s for s in after if s[0] > 0.5]
    still = next((s for s in moving if s[3] < 0.3), None)
    landing = next((s for s in after if s[4] == LAND), None)
    result.update(
        {
            "speed at the harm (m/s)": round(after[0][3], 2) if after else None,
            "still (< 0.3 m/s) after (s)": round(still[0], 1) if still else None,
            "metres on when still": round(still[1], 1) if still else None,
            "LAND mode after (s)": round(landing[0], 1) if landing else None,
            "furthest on (m)": round(max(s[1] for s in after), 1) if after else None,
            "summon target (m on)": round(result["target"][0] - result["here"][0], 1),
            "height at the end (m)": round(after[-1][2], 1) if after else None,
            "texts": [text for t, text in watcher.texts if t >= t0][:8],
        }
    )
    if px4_log:  # what PX4's console said after the harm
        with open(px4_log, errors="replace") as handle:
            handle.seek(log_at)
            said = [line.strip() for line in handle if "WARN" in line or "INFO" in line]
        result["PX4 said"] = said[:12]
    return result


def _free_udp() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--vehicle", choices=("px4", "sim"), default="sim")
    parser.add_argument("--scenario", choices=("sigterm", "sigkill", "cut"), default="sigkill")
    parser.add_argument("--px4-log", help="PX4's console output, to quote what it said")
    parser.add_argument("--child", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child:
        os.setpgrp()  # SIGINT to the bench is not the service's
        asyncio.run(_child(args.child))
        raise SystemExit(0)
    print(json.dumps(run(args.vehicle, args.scenario, args.px4_log), indent=2), flush=True)
