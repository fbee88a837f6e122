"""Hosts on one machine: network namespaces on one virtual switch, for tests over a network.

Each host is a namespace with ``eth0`` (a veth pair whose other end is a port of a bridge
that lives in a switch namespace of its own); the test process joins the switch too, as an
observer, with one veth in its own namespace. Cutting a host off is taking its switch port
down: its processes keep running, and nothing they send arrives. Addresses are in
198.18.0.0/15 (RFC 2544's range for tests of network equipment), one /24 per test run; no
packet leaves the switch. Needs root (``ip netns add``); :func:`can_make_hosts` says whether
this machine lets it.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import signal
import socket
import subprocess
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path


def _ip(*args: str) -> None:
    subprocess.run(["ip", *args], check=True, capture_output=True, timeout=10)


def can_make_hosts() -> str:
    """Empty if namespaces can be made here, else why not."""
    if shutil.which("ip") is None:
        return "no 'ip' command (iproute2)"
    if os.geteuid() != 0:
        return "network namespaces need root"
    probe = f"pmprobe{os.getpid()}"
    done = subprocess.run(["ip", "netns", "add", probe], capture_output=True, text=True)
    if done.returncode != 0:
        return f"ip netns add failed: {done.stderr.strip()}"
    subprocess.run(["ip", "netns", "del", probe], capture_output=True)
    return ""


@dataclass
class Host:
    name: str
    namespace: str
    address: str
    port: str  # the switch port (interface in the switch namespace)


@dataclass
class Network:
    """A switch, hosts on it, and the processes started on them; :meth:`close` removes all."""

    tag: str = field(default_factory=lambda: f"pm{os.getpid() % 100000}")
    hosts: dict[str, Host] = field(default_factory=dict)
    processes: list[subprocess.Popen] = field(default_factory=list)
    observer: str = ""

    def __post_init__(self) -> None:
        self.subnet = f"198.18.{os.getpid() % 250}"
        self.switch = f"{self.tag}-sw"
        _ip("netns", "add", self.switch)
        _ip("-n", self.switch, "link", "add", "br0", "type", "bridge")
        _ip("-n", self.switch, "link", "set", "br0", "up")

    def add_host(self, name: str) -> Host:
        index = len(self.hosts) + 1
        host = Host(name, f"{self.tag}-{name}", f"{self.subnet}.{index}", f"sw{index}")
        _ip("netns", "add", host.namespace)
        _ip("-n", host.namespace, "link", "set", "lo", "up")
        _ip("link", "add", "name", "eth0", "netns", host.namespace, "type", "veth",
            "peer", "name", host.port, "netns", self.switch)  # fmt: skip
        _ip("-n", self.switch, "link", "set", host.port, "master", "br0", "up")
        _ip("-n", host.namespace, "addr", "add", f"{host.address}/24", "dev", "eth0")
        _ip("-n", host.namespace, "link", "set", "eth0", "up")
        self.hosts[name] = host
        return host

    def join(self) -> str:
        """Put this process's own namespace on the switch; return its address."""
        self.observer = f"{self.tag}o"
        _ip("link", "add", "name", self.observer, "type", "veth",
            "peer", "name", "sw0", "netns", self.switch)  # fmt: skip
        _ip("-n", self.switch, "link", "set", "sw0", "master", "br0", "up")
        _ip("addr", "add", f"{self.subnet}.100/24", "dev", self.observer)
        _ip("link", "set", self.observer, "up")
        return f"{self.subnet}.100"

    def cut(self, name: str) -> None:
        """Take the host off the switch (its cable pulled)."""
        _ip("-n", self.switch, "link", "set", self.hosts[name].port, "down")

    def restore(self, name: str) -> None:
        _ip("-n", self.switch, "link", "set", self.hosts[name].port, "up")

    def start(self, name: str, argv: Sequence[str], log: Path, env: dict | None = None):
        """Run ``argv`` on host ``name``, output to ``log``."""
        with open(log, "a") as out:
            process = subprocess.Popen(
                ["ip", "netns", "exec", self.hosts[name].namespace, *argv],
                stdout=out,
                stderr=subprocess.STDOUT,
                env={**os.environ, "PYTHONUNBUFFERED": "1", **(env or {})},
            )
        self.processes.append(process)
        return process

    def close(self) -> None:
        for process in self.processes:
            if process.poll() is None:
                process.send_signal(signal.SIGINT)
        deadline = time.monotonic() + 15
        for process in self.processes:
            with contextlib.suppress(subprocess.TimeoutExpired):
                process.wait(timeout=max(0.1, deadline - time.monotonic()))
            if process.poll() is None:
                process.kill()
                process.wait()
        if self.observer:
            subprocess.run(["ip", "link", "del", self.observer], capture_output=True)
        for host in self.hosts.values():
            subprocess.run(["ip", "netns", "del", host.namespace], capture_output=True)
        subprocess.run(["ip", "netns", "del", self.switch], capture_output=True)


def reachable(address: str, port: int) -> bool:
    """A TCP connection to ``address:port`` opens (from this process's namespace)."""
    with contextlib.suppress(OSError), socket.create_connection((address, port), timeout=1.0):
        return True
    return False
