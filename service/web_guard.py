"""What every HTTP request meets before the API: the ``Host`` and ``Origin`` checks, and the
headers that keep a browser from misusing the answers (an ASGI middleware, style rule: one job).

* **Host** (DNS rebinding): a web page on ``evil.example`` whose name an attacker points at
  127.0.0.1 reaches this service with ``Host: evil.example``. Only an IP literal,
  ``localhost``, this machine's own names and ``allowed_hosts`` are served; any other
  ``Host`` is answered 400 before the API sees the request.
* **Origin** (cross-site requests): a page on another site may send a "simple" request, a
  ``text/plain`` POST, without asking first. Every request that is not a GET, HEAD or
  OPTIONS and that a browser marks as coming from another origin (``Origin`` not this
  service's own, or ``Sec-Fetch-Site: cross-site``) is refused 403, **the stop too**: a stop
  from a foreign page would do no harm to the drone (it brakes and holds) but it latches
  gesture control off, so any page the operator happens to visit could keep the drone
  grounded; and no one's real stop comes from another site (the console is served from here;
  ``curl`` and scripts send no ``Origin``). The console on another origin is allowed by
  naming it in ``allowed_origins``.
* **Headers** on every answer: a Content-Security-Policy that lets the console run only its
  own scripts and connect only here, framed by nobody (``frame-ancestors 'none'``,
  ``X-Frame-Options: DENY``: no click-jacking of the STOP or LAND button), no MIME sniffing,
  no referrer. FastAPI's ``/docs`` and ``/redoc`` load their page from a CDN and are left out
  of the policy.
"""

from __future__ import annotations

import ipaddress
import json
import socket
from collections.abc import Awaitable, Callable, Iterable
from typing import Any
from urllib.parse import urlsplit

Scope = dict[str, Any]
Message = dict[str, Any]
ASGIApp = Callable[
    [Scope, Callable[[], Awaitable[Message]], Callable[[Message], Awaitable[None]]], Awaitable[None]
]

CSP = (
    "default-src 'self'; script-src 'self'; style-src 'self'; img-src 'self' blob: data:; "
    "connect-src 'self'; frame-ancestors 'none'; base-uri 'none'; form-action 'self'; "
    "object-src 'none'"
)
SECURITY_HEADERS = [
    (b"x-frame-options", b"DENY"),
    (b"x-content-type-options", b"nosniff"),
    (b"referrer-policy", b"no-referrer"),
]
SAFE_METHODS = {"GET", "HEAD", "OPTIONS"}
UNPOLICED = ("/docs", "/redoc")  # FastAPI's API pages: their script comes from a CDN


def own_names(extra: Iterable[str] = ()) -> set[str]:
    """The host names this service answers to: localhost, this machine's names, ``extra``."""
    names = {"localhost", socket.gethostname().lower(), socket.getfqdn().lower()}
    return names | {name.lower() for name in extra}


def host_of(value: str) -> str:
    """``Host`` header value -> the host alone, lower case (``[::1]:80`` -> ``::1``)."""
    value = value.strip().lower()
    if value.startswith("["):
        return value[1 : value.find("]")] if "]" in value else value
    return value.rsplit(":", 1)[0] if value.count(":") == 1 else value


def _is_ip(host: str) -> bool:
    try:
        ipaddress.ip_address(host)
        return True
    except ValueError:
        return False


class WebGuard:
    """The ASGI middleware (module docstring) around ``app``."""

    def __init__(
        self, app: ASGIApp, allowed_hosts: Iterable[str] = (), allowed_origins: Iterable[str] = ()
    ):
        self.app = app
        self.names = own_names(allowed_hosts)
        self.origins = {origin.rstrip("/").lower() for origin in allowed_origins}

    async def __call__(self, scope: Scope, receive, send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        headers = {k.decode("latin-1").lower(): v.decode("latin-1") for k, v in scope["headers"]}
        host = headers.get("host", "")
        if not self.host_allowed(host):
            await _refuse(send, 400, "this service does not answer to that Host")
            return
        if scope["method"] not in SAFE_METHODS and self.cross_origin(headers, host):
            await _refuse(send, 403, "cross-origin request refused")
            return
        policed = not scope["path"].startswith(UNPOLICED)

        async def send_with_headers(message: Message) -> None:
            if message["type"] == "http.response.start":
                message["headers"] = [
                    *message.get("headers", []),
                    *SECURITY_HEADERS,
                    *([(b"content-security-policy", CSP.encode())] if policed else []),
                ]
            await send(message)

        await self.app(scope, receive, send_with_headers)

    def host_allowed(self, host: str) -> bool:
        name = host_of(host)
        return bool(name) and (_is_ip(name) or name in self.names)

    def cross_origin(self, headers: dict[str, str], host: str) -> bool:
        """Whether a browser says this request comes from another origin."""
        origin = headers.get("origin")
        if origin is not None:
            if origin.rstrip("/").lower() in self.origins:
                return False
            parts = urlsplit(origin)
            return origin == "null" or parts.netloc.lower() != host.strip().lower()
        return headers.get("sec-fetch-site") == "cross-site"


async def _refuse(send, status: int, why: str) -> None:
    body = json.dumps({"detail": why}).encode()
    await send(
        {
            "type": "http.response.start",
            "status": status,
            "headers": [
                (b"content-type", b"application/json"),
                (b"content-length", str(len(body)).encode()),
                *SECURITY_HEADERS,
            ],
        }
    )
    await send({"type": "http.response.body", "body": body})
