"""docker/: everything about the deployment that can be checked without a Docker engine.

No engine runs here, so the image is never built in CI. What is checked instead: the compose
commands parse with the real command line, the settings file loads, the ports line up, the
router's config is exactly what ``pantomime router --zenohd-config`` writes for the policy,
the Dockerfile copies every package and runs tini, and the roles, started as separate
processes with exactly the compose commands and settings (host names -> 127.0.0.1, ports ->
free ones, the router played by ``pantomime router`` with the same policy), find each other
over Zenoh and MAVLink, with the credentials the compose file passes.
"""

from __future__ import annotations

import argparse
import importlib
import json
import os
import re
import signal
import subprocess
import sys
import tomllib
from pathlib import Path

import httpx
import pytest

yaml = pytest.importorskip("yaml")

from cli.main import SUBCOMMANDS  # noqa: E402
from contract.session import AccessPolicy  # noqa: E402
from recogniser.types import BEHAVIOURS  # noqa: E402
from service.router import zenohd_config  # noqa: E402
from service.settings import load_settings  # noqa: E402
from service.testing import free_tcp_port, poll_until  # noqa: E402
from sim.testing import free_udp_port  # noqa: E402

REPO = Path(__file__).resolve().parents[2]
DOCKER = REPO / "docker"
TOKEN = "deployment-test-token"
PASSWORDS = {"pantomime": "service-password", "tracker": "tracker-password"}
PANTOMIME_ROLES = {"service", "sim", "tracker"}


@pytest.fixture(scope="module")
def compose() -> dict:
    return yaml.safe_load((DOCKER / "compose.yaml").read_text())


def command(compose: dict, role: str) -> list[str]:
    return [str(part) for part in compose["services"][role]["command"]]


def parse(argv: list[str]) -> argparse.Namespace:
    """``pantomime ARGV`` parsed by the subcommand's own parser (SystemExit if it refuses)."""
    module = importlib.import_module(SUBCOMMANDS[argv[0]][0])
    parser = argparse.ArgumentParser(prog=f"pantomime {argv[0]}")
    module.configure(parser)
    return parser.parse_args(argv[1:])


def port_of(endpoint: str) -> int:
    return int(endpoint.rsplit(":", 1)[1])


def test_every_compose_command_is_a_valid_pantomime_command(compose: dict) -> None:
    assert set(compose["services"]) == {"router", "service", "sim", "px4", "tracker"}
    for role in PANTOMIME_ROLES:
        assert compose["services"][role]["image"] == "pantomime:latest", role
    assert compose["services"]["router"]["image"].startswith("eclipse/zenoh:1.10")
    assert compose["services"]["px4"]["profiles"] == ["px4"]
    serve = parse(command(compose, "service"))
    assert serve.config == "/etc/pantomime/service.toml"
    sim = parse(command(compose, "sim"))
    assert sim.sim_command == "run" and sim.host == "service"
    tracker = parse(command(compose, "tracker"))
    assert tracker.mode == "client" and tracker.connect == ["tcp/router:7447"]
    assert tracker.zenoh_user == "tracker"
    assert set(tracker.scripted.split(",")) <= set(BEHAVIOURS)


def test_the_settings_load_and_the_ports_line_up(compose: dict) -> None:
    service = compose["services"]["service"]
    assert "./service.toml:/etc/pantomime/service.toml:ro" in service["volumes"]
    settings = load_settings(DOCKER / "service.toml", token=TOKEN, zenoh_password="x" * 12)
    assert not settings.gesture_control
    assert settings.token == TOKEN  # the file holds none; it comes from the environment
    for secret in ("PANTOMIME_TOKEN", "PANTOMIME_ZENOH_PASSWORD"):
        assert f"{secret}:?" in service["environment"][secret]
    assert "token" not in tomllib.loads((DOCKER / "service.toml").read_text())
    # Zenoh: the service joins the router as the "pantomime" user and listens on nothing.
    assert settings.zenoh_mode == "client" and settings.zenoh_listen == []
    assert settings.zenoh_connect == ["tcp/router:7447"] and settings.zenoh_user == "pantomime"
    router = compose["services"]["router"]
    config = json.loads(_without_comments((DOCKER / "zenohd.json5").read_text()))
    zenoh_port = port_of(config["listen"]["endpoints"][0])
    assert zenoh_port == port_of(parse(command(compose, "tracker")).connect[0])
    assert f"{zenoh_port}:{zenoh_port}" in router["ports"]
    assert router["secrets"] == ["zenoh-users"]
    mavlink_port = port_of(settings.drone_url or "")
    assert settings.drone_url.startswith("udpin://0.0.0.0:")  # type: ignore[union-attr]
    assert settings.vehicle_network_trusted  # the compose network; documented as such
    assert mavlink_port == parse(command(compose, "sim")).base_port
    published = service["ports"]
    assert f"{mavlink_port}:{mavlink_port}/udp" in published
    assert settings.host == "0.0.0.0"  # inside the container; published on localhost only
    assert f"127.0.0.1:{settings.port}:{settings.port}" in published
    px4 = compose["services"]["px4"]
    assert px4["command"] == [service["networks"]["field"]["ipv4_address"]]


def _without_comments(text: str) -> str:
    return "\n".join(line for line in text.splitlines() if not line.lstrip().startswith("//"))


def test_the_router_config_is_the_policy_pantomime_writes(tmp_path) -> None:
    users = tmp_path / "users"
    users.write_text("".join(f"{u}:{p}\n" for u, p in PASSWORDS.items()))
    policy = AccessPolicy(users, services=("pantomime",), trackers={"tracker": ["alice"]})
    expected = zenohd_config(["tcp/0.0.0.0:7447"], policy, "/run/secrets/zenoh-users")
    committed = json.loads(_without_comments((DOCKER / "zenohd.json5").read_text()))
    assert committed == expected, "regenerate docker/zenohd.json5 (docker/README.md)"
    assert committed["access_control"]["default_permission"] == "deny"


def test_the_dockerfile_copies_every_package_and_installs_real_extras() -> None:
    dockerfile = (DOCKER / "Dockerfile").read_text()
    project = tomllib.loads((REPO / "pyproject.toml").read_text())
    packages = {p.rstrip("*") for p in project["tool"]["setuptools"]["packages"]["find"]["include"]}
    copied = set(re.findall(r"^COPY (\w+) \1$", dockerfile, flags=re.MULTILINE))
    assert copied == packages
    for name in re.search(r"^COPY ((?:\S+ )+)\./$", dockerfile, re.MULTILINE)[1].split():  # type: ignore[index]
        assert (REPO / name).is_file(), name
    [extras] = re.findall(r'pip install --no-cache-dir "\.\[([\w,]+)\]"', dockerfile)
    assert set(extras.split(",")) <= set(project["project"]["optional-dependencies"])
    assert re.search(r'^ENTRYPOINT \["tini", "--", "pantomime"\]$', dockerfile, re.MULTILINE)
    assert "install -y --no-install-recommends tini" in dockerfile


def _localised(text: str, ports: dict[int, int]) -> str:
    """The compose world on one machine: host names and 0.0.0.0 -> 127.0.0.1, free ports."""
    text = text.replace("tcp/router:", "tcp/127.0.0.1:").replace("0.0.0.0", "127.0.0.1")
    for old, new in ports.items():
        text = re.sub(rf"\b{old}\b", str(new), text)
    return text


def _start(argv: list[str], env: dict, log: Path) -> subprocess.Popen:
    """Start ``pantomime ARGV``; its output goes to ``log`` (a pipe could fill and block it)."""
    with open(log, "w") as out:
        return subprocess.Popen(
            [sys.executable, "-m", "cli", *argv],
            env=env,
            stdout=out,
            stderr=subprocess.STDOUT,
            text=True,
            start_new_session=True,
        )


def test_the_three_roles_find_each_other_as_separate_processes(compose, tmp_path) -> None:
    ports = {7447: free_tcp_port(), 8000: free_tcp_port(), 14540: free_udp_port()}
    settings_file = tmp_path / "service.toml"
    settings_file.write_text(_localised((DOCKER / "service.toml").read_text(), ports))
    users = tmp_path / "zenoh-users"
    users.write_text("".join(f"{u}:{p}\n" for u, p in PASSWORDS.items()))
    env = {**os.environ, "PANTOMIME_TOKEN": TOKEN}
    secrets = {
        "service": {"PANTOMIME_ZENOH_PASSWORD": PASSWORDS["pantomime"]},
        "tracker": {"PANTOMIME_ZENOH_PASSWORD": PASSWORDS["tracker"]},
        "sim": {},
    }
    # The router: compose runs zenohd with docker/zenohd.json5, here the same policy runs in
    # pantomime's Python router.
    router = ["router", "--listen", f"tcp/127.0.0.1:{ports[7447]}", "--users-file", str(users),
              "--services", "pantomime", "--trackers", "tracker=alice"]  # fmt: skip

    def role(name: str) -> list[str]:
        argv = [_localised(part, ports) for part in command(compose, name)]
        argv = ["127.0.0.1" if part == "service" else part for part in argv]  # --host service
        return [str(settings_file) if p == "/etc/pantomime/service.toml" else p for p in argv]

    logs = {name: tmp_path / f"{name}.log" for name in ("router", "service", "sim", "tracker")}
    processes = {"router": _start(router, env, logs["router"])}
    processes["service"] = _start(role("service"), {**env, **secrets["service"]}, logs["service"])
    try:
        rest = f"http://127.0.0.1:{ports[8000]}"
        assert poll_until(lambda: _get(rest, "/health") is not None, 60), _output(processes, logs)
        processes["sim"] = _start(role("sim"), env, logs["sim"])
        processes["tracker"] = _start(
            role("tracker"), {**env, **secrets["tracker"]}, logs["tracker"]
        )
        assert poll_until(lambda: (_get(rest, "/health") or {}).get("drone") == "connected", 60), (
            _output(processes, logs)
        )

        def recognised() -> set[str]:
            history = _get(rest, "/history/alice?limit=200") or []
            return {d["behaviour"] for d in history if d["changed"]}

        assert poll_until(lambda: {"take_off", "hover"} <= recognised(), 90), _output(
            processes, logs
        )
        metrics = _get(rest, "/metrics")
        assert metrics["frames_dropped"] == 0 and metrics["frames_rejected"] == 0
        assert metrics["intents"] == 0  # gesture control is off in the deployment settings
        assert _get(rest, "/drone")["armed"] is False
        console = httpx.get(f"{rest}/console/", timeout=2.0)  # the operator's console
        assert console.status_code == 200 and 'id="stop"' in console.text
    finally:
        for process in processes.values():
            if process.poll() is None:
                os.killpg(process.pid, signal.SIGINT)
        for process in processes.values():
            try:
                process.wait(timeout=20)
            except subprocess.TimeoutExpired:
                os.killpg(process.pid, signal.SIGKILL)
                process.wait()
    # `pantomime serve` says what it recognises and that gestures do not fly it yet.
    said = logs["service"].read_text()
    assert "alice: take_off (confidence" in said and "gesture control off" in said
    assert f"operator's console: open http://127.0.0.1:{ports[8000]}/console/" in said
    assert processes["service"].returncode == 0  # SIGINT is a clean stop


def _get(base: str, path: str):
    try:
        reply = httpx.get(base + path, timeout=2.0, headers={"Authorization": f"Bearer {TOKEN}"})
    except httpx.HTTPError:
        return None
    return reply.json() if reply.status_code == 200 else None


def _output(processes: dict[str, subprocess.Popen], logs: dict[str, Path]) -> str:
    """What the roles printed so far (for a failure message); stops the ones still running."""
    lines = []
    for name, process in processes.items():
        if process.poll() is None:
            os.killpg(process.pid, signal.SIGINT)
        try:
            process.wait(timeout=10)
        except subprocess.TimeoutExpired:
            pass
        text = logs[name].read_text()[-2000:]
        lines.append(f"--- {name} (exit {process.returncode}):\n{text}")
    return "\n".join(lines)
