"""Every role stops on SIGTERM when it runs as PID 1, as it does in a container.

The kernel drops a signal sent to a PID namespace's init if that process has no handler
for it, so a Python program that never installs one ignores ``docker stop`` until it is
killed 10 s later. The image runs tini as PID 1 (Dockerfile); each pantomime command also
handles SIGTERM itself, which is what is checked here: each role is started as PID 1 of a
fresh PID namespace (``unshare --pid``, root), then sent SIGTERM from outside.
"""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from service.testing import free_tcp_port, poll_until
from sim.testing import free_udp_port


def _can_make_pid_namespaces() -> bool:
    if shutil.which("unshare") is None:
        return False
    done = subprocess.run(["unshare", "--pid", "--fork", "true"], capture_output=True)
    return done.returncode == 0


pytestmark = pytest.mark.skipif(
    not _can_make_pid_namespaces(), reason="needs root to make PID namespaces (unshare --pid)"
)


def _roles(tmp_path: Path) -> dict[str, tuple[list[str], str]]:
    users = tmp_path / "users"
    users.write_text("pantomime:service-password\n")
    zenoh = f"tcp/127.0.0.1:{free_tcp_port()}"
    return {
        "sim": (["sim", "run", "--base-port", str(free_udp_port())], "vehicle sysid"),
        "publish": (
            ["publish", "--scripted", "hover", "--loop", "50", "--connect", zenoh, "--wait", "60"],
            "publishing",
        ),
        "serve": (
            ["serve", "--port", str(free_tcp_port()), "--zenoh-listen", zenoh, "--drone-url", ""],
            "pantomime service: REST",
        ),
        "router": (
            ["router", "--listen", zenoh, "--users-file", str(users), "--services", "pantomime"],
            "listening on",
        ),
    }


def _init_of(unshare: subprocess.Popen) -> int:
    """The host PID of the namespace's PID 1: the child ``unshare --fork`` started."""
    children = Path(f"/proc/{unshare.pid}/task/{unshare.pid}/children")
    assert poll_until(lambda: children.read_text().split(), 10)
    return int(children.read_text().split()[0])


@pytest.mark.parametrize("role", ["sim", "publish", "serve", "router"])
def test_sigterm_stops_a_role_running_as_pid_1(role, tmp_path) -> None:
    argv, ready = _roles(tmp_path)[role]
    log = tmp_path / f"{role}.log"
    with open(log, "w") as out:
        unshare = subprocess.Popen(
            ["unshare", "--pid", "--fork", "--kill-child", sys.executable, "-m", "cli", *argv],
            stdout=out,
            stderr=subprocess.STDOUT,
            env={**os.environ, "PYTHONUNBUFFERED": "1"},
        )
    try:
        init = _init_of(unshare)
        assert poll_until(lambda: ready in log.read_text(), 60), log.read_text()[-2000:]
        os.kill(init, signal.SIGTERM)
        unshare.wait(timeout=15)  # the default would be: ignored, until docker's SIGKILL
    finally:
        if unshare.poll() is None:
            unshare.send_signal(signal.SIGKILL)
            unshare.wait()
    assert unshare.returncode == 0, log.read_text()[-2000:]
