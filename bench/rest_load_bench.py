"""Issue 19, findings 5 and 6: the stop under a flood of ``/events`` clients, and memory
under a flood of new user names with the console open.

The stop under load
    ``pantomime serve`` (a process, REST with an operator and a read token, the simulator
    as its vehicle) and an attacker process that opens C connections to ``GET /events`` and
    reads whatever each is sent, as EventSource would; half ask without a token, half with
    the read token (the most a leaked read token gives: the service serves
    ``max_event_streams`` of them and refuses the rest, 429). Once every connection has its
    answer (and stays open), this process times ``POST /control/stop`` over fresh
    connections (each one as a person's ``curl`` or the console's button sends it) and
    ``GET /metrics``; beside it, the same with no attacker (the peer in the same run). With
    ``--service-src DIR`` the service runs from another checkout (the code before the fix).

Memory with the console open
    ``pantomime serve`` (a process) with one ``/events`` stream open and read (the console),
    and a flood of new user names over Zenoh (one frame each, 300 a second); the service's
    resident memory is sampled each minute. Before the fix ``runtime._skeleton_due`` kept
    every name for good (+10.3 MB in 240 s).

Run: ``python -m bench.rest_load_bench [--quick] [--clients 8000] [--minutes 10]
[--service-src DIR] [--only stop|memory]`` (the full run about 14 minutes; quick: 2,000
clients, 2 minutes). ``DIR`` is a checkout of the code before the fix (``git archive
0d9611e | tar -x -C DIR``); ``PANTOMIME_BENCH_BEFORE=DIR python -m bench.run --only
rest_load_bench`` measures both in one run.
"""

from __future__ import annotations

import argparse
import os
import resource
import signal
import socket
import subprocess
import sys
import tempfile
import textwrap
import threading
import time
from pathlib import Path

import numpy as np

COMMAND = "python -m bench.rest_load_bench"
TOKEN = "bench-operator-token"
READ_TOKEN = "bench-read-token"


def _free_port(kind: int = socket.SOCK_STREAM) -> int:
    with socket.socket(socket.AF_INET, kind) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


ATTACKER = textwrap.dedent(
    """
    import asyncio, sys
    port, clients, read_token = int(sys.argv[1]), int(sys.argv[2]), sys.argv[3]
    answered = {}
    held = []

    async def one(i):
        while True:
            try:
                reader, writer = await asyncio.open_connection("127.0.0.1", port)
                break
            except OSError:
                await asyncio.sleep(0.2)
        auth = f"Authorization: Bearer {read_token}\\r\\n" if i % 2 else ""
        writer.write(f"GET /events HTTP/1.1\\r\\nHost: 127.0.0.1\\r\\n{auth}\\r\\n".encode())
        held.append(writer)
        status = (await reader.readline()).split(b" ")[1:2]
        key = status[0].decode() if status else "closed"
        answered[key] = answered.get(key, 0) + 1
        while await reader.read(65536):  # read what it is sent, as EventSource does
            pass

    async def main():
        tasks = []
        for i in range(clients):
            tasks.append(asyncio.create_task(one(i)))
            if i % 200 == 199:
                await asyncio.sleep(0.05)
        while sum(answered.values()) < clients:
            await asyncio.sleep(0.5)
        print("answered", answered, flush=True)
        await asyncio.gather(*tasks, return_exceptions=True)

    asyncio.run(main())
    """
)


def _raise_file_limit() -> None:
    _, hard = resource.getrlimit(resource.RLIMIT_NOFILE)
    resource.setrlimit(resource.RLIMIT_NOFILE, (hard, hard))


def _http(port: int, request: bytes) -> float:
    """Seconds from connecting to the end of the answer's status line (a fresh connection)."""
    started = time.perf_counter()
    with socket.create_connection(("127.0.0.1", port), timeout=30) as s:
        s.sendall(request)
        s.makefile("rb").readline()
    return time.perf_counter() - started


def _timings(port: int, n: int) -> tuple[list[float], list[float]]:
    stop = b"POST /control/stop HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Length: 0\r\n\r\n"
    metrics = (
        f"GET /metrics HTTP/1.1\r\nHost: 127.0.0.1\r\nAuthorization: Bearer {TOKEN}\r\n\r\n"
    ).encode()
    stops, reads = [], []
    for _ in range(n):
        stops.append(_http(port, stop))
        reads.append(_http(port, metrics))
        time.sleep(0.2)
    return stops, reads


def _serve(
    port: int, mavlink: int | None, source: str | None, log: Path, zenoh_listen: str = ""
) -> subprocess.Popen:
    """``pantomime serve`` on ``port`` (from ``source``, a checkout, if given)."""
    listen = f'["{zenoh_listen}"]' if zenoh_listen else "[]"
    env = {**os.environ, "PANTOMIME_TOKEN": TOKEN, "PANTOMIME_ZENOH_LISTEN": listen}
    if source is None:
        env["PANTOMIME_READ_TOKEN"] = READ_TOKEN
    else:  # the code before the fix has no read token
        env["PYTHONPATH"] = source
    drone = f"udpin://127.0.0.1:{mavlink}" if mavlink is not None else ""
    argv = [sys.executable, "-m", "cli", "serve", "--port", str(port),
            "--drone-url", drone, "--log-level", "WARNING"]  # fmt: skip
    return subprocess.Popen(
        argv, env=env, cwd=source or None, stdout=log.open("w"), stderr=subprocess.STDOUT,
        preexec_fn=_raise_file_limit,
    )  # fmt: skip


def _stop_under_load(clients: int, source: str | None) -> list[dict]:
    port, mavlink = _free_port(), _free_port(socket.SOCK_DGRAM)
    where = "" if source is None else f" --service-src {source}"
    command = f"{COMMAND} --only stop --clients {clients}{where}"
    label = "before the fix" if source is not None else "now"
    with tempfile.TemporaryDirectory() as tmp:
        sim = subprocess.Popen(
            [sys.executable, "-m", "cli", "sim", "run", "--base-port", str(mavlink)],
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
        )  # fmt: skip
        service = _serve(port, mavlink, source, Path(tmp) / "service.log")
        attacker = None
        try:
            _wait_for_rest(port, service, Path(tmp) / "service.log")
            time.sleep(3.0)  # the vehicle connects
            quiet_stops, quiet_reads = _timings(port, 20)
            attacker = subprocess.Popen(
                [sys.executable, "-c", ATTACKER, str(port), str(clients), READ_TOKEN],
                stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True,
                preexec_fn=_raise_file_limit,
            )  # fmt: skip
            assert attacker.stdout is not None
            answered = attacker.stdout.readline().strip()  # every connection has its answer
            time.sleep(2.0)
            loaded_stops, loaded_reads = _timings(port, 40)
            rss = _rss_mb(service.pid)
        finally:
            for process in (attacker, service, sim):
                if process is not None and process.poll() is None:
                    process.send_signal(signal.SIGINT)
            for process in (attacker, service, sim):
                if process is not None:
                    try:
                        process.wait(20)
                    except subprocess.TimeoutExpired:
                        process.kill()

    def ms(values: list[float], q: float) -> float:
        return round(float(np.percentile(values, q)) * 1e3, 1)

    return [
        _row(f"POST /control/stop answered, no /events clients, p50 ({label})",
             ms(quiet_stops, 50), "ms", command),
        _row(f"POST /control/stop answered with {clients} /events clients, p50 ({label})",
             ms(loaded_stops, 50), "ms", command),
        _row(f"POST /control/stop answered with {clients} /events clients, max ({label})",
             ms(loaded_stops, 100), "ms", command),
        _row(f"GET /metrics with {clients} /events clients, p50 ({label})",
             ms(loaded_reads, 50), "ms", command),
        _row(f"GET /metrics, no /events clients, p50 ({label})", ms(quiet_reads, 50), "ms",
             command),
        _row(f"stop p50 under load / quiet ({label})",
             round(ms(loaded_stops, 50) / max(ms(quiet_stops, 50), 0.1), 1), "ratio", command),
        _row(f"what the {clients} /events clients were answered ({label})",
             answered.removeprefix("answered "), "HTTP status: count", command),
        _row(f"service resident memory with {clients} clients ({label})", rss, "MB", command),
    ]  # fmt: skip


def _wait_for_rest(port: int, service: subprocess.Popen, log: Path) -> None:
    deadline = time.monotonic() + 90
    while True:
        try:
            _http(port, b"GET /health HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n")
            return
        except OSError:
            if time.monotonic() > deadline or service.poll() is not None:
                raise RuntimeError(log.read_text()[-2000:]) from None
            time.sleep(0.3)


def _rss_mb(pid: int) -> float:
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return round(int(line.split()[1]) / 1024, 1)
    return float("nan")


def _row(quantity: str, value, unit: str, command: str) -> dict:
    return {"quantity": quantity, "value": value, "unit": unit, "command": command}


def _memory_under_new_names(minutes: float, source: str | None) -> list[dict]:
    """``pantomime serve`` (a process) with the console's stream open (one ``/events``
    client reading everything), and 300 new user names a second over Zenoh, one frame each,
    for ``minutes``; the service's resident memory each minute."""
    import zenoh

    from contract import keys
    from contract.payload import encode_frame
    from contract.session import make_config
    from recogniser.joints import JOINTS

    where = "" if source is None else f" --service-src {source}"
    command = f"{COMMAND} --only memory --minutes {minutes:g}{where}"
    label = "before the fix" if source is not None else "now"
    port, zport = _free_port(), _free_port()
    endpoint = f"tcp/127.0.0.1:{zport}"
    frame = encode_frame(0.0, np.zeros((len(JOINTS), 3)))
    samples: list[tuple[float, float]] = []
    done = threading.Event()

    def console() -> None:  # the console's stream: read everything, as the page does
        request = (f"GET /events HTTP/1.1\r\nHost: 127.0.0.1\r\n"
                   f"Authorization: Bearer {TOKEN}\r\n\r\n").encode()  # fmt: skip
        with socket.create_connection(("127.0.0.1", port), timeout=5) as s:
            s.sendall(request)
            s.settimeout(1.0)
            while not done.is_set():
                try:
                    if not s.recv(65536):
                        return
                except TimeoutError:
                    continue

    def flood() -> None:
        with zenoh.open(make_config(connect=[endpoint])) as session:
            time.sleep(1.0)
            n, t0 = 0, time.monotonic()
            while not done.is_set():
                session.put(keys.joints(f"walker{n}"), frame)
                n += 1
                delay = t0 + n / 300 - time.monotonic()
                if delay > 0:
                    time.sleep(delay)

    with tempfile.TemporaryDirectory() as tmp:
        log = Path(tmp) / "service.log"
        service = _serve(port, None, source, log, zenoh_listen=endpoint)
        try:
            _wait_for_rest(port, service, log)
            threads = [threading.Thread(target=f, daemon=True) for f in (console, flood)]
            for thread in threads:
                thread.start()
            t0 = time.monotonic()
            while time.monotonic() - t0 < minutes * 60:
                time.sleep(min(60.0, minutes * 60 / 4))
                samples.append((time.monotonic() - t0, _rss_mb(service.pid)))
        finally:
            done.set()
            if service.poll() is None:
                service.send_signal(signal.SIGINT)
            try:
                service.wait(20)
            except subprocess.TimeoutExpired:
                service.kill()
    (t_first, first), (t_last, last) = samples[0], samples[-1]
    return [
        _row(f"service memory after {t_first:.0f} s of new names, console open ({label})",
             first, "MB", command),
        _row(f"service memory after {t_last:.0f} s ({label})", last, "MB", command),
        _row(f"growth between those samples ({label})", round(last - first, 1), "MB", command),
        _row(f"every sample ({label})", ", ".join(f"{t:.0f} s: {m}" for t, m in samples), "MB",
             command),
    ]  # fmt: skip


def measure(quick: bool = False, clients: int | None = None, minutes: float | None = None,
            service_src: str | None = None, only: str | None = None) -> list[dict]:  # fmt: skip
    """The rows; ``make bench`` also measures the code before the fix when
    ``PANTOMIME_BENCH_BEFORE`` names its checkout (the peer in the same run)."""
    clients = clients or (2000 if quick else 8000)
    minutes = minutes or (2.0 if quick else 10.0)
    before = os.environ.get("PANTOMIME_BENCH_BEFORE")
    sources = [service_src] if service_src is not None or not before else [None, before]
    rows: list[dict] = []
    for source in sources:
        if only in (None, "stop"):
            rows += _stop_under_load(clients, source)
        if only in (None, "memory"):
            rows += _memory_under_new_names(minutes, source)
    return rows


if __name__ == "__main__":
    from bench import table

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--clients", type=int)
    parser.add_argument("--minutes", type=float)
    parser.add_argument("--service-src", help="run the service from this checkout")
    parser.add_argument("--only", choices=("stop", "memory"))
    args = parser.parse_args()
    _raise_file_limit()
    rows = measure(args.quick, args.clients, args.minutes, args.service_src, args.only)
    print(table(rows), flush=True)
