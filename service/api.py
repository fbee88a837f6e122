"""REST for dashboards and operators (FastAPI; OpenAPI docs at ``/docs``), and the
operator's console (``/console/``, :mod:`service.console`).

Reads (every GET but ``/health`` and the console's static files) need ``Authorization:
Bearer <token>`` with the operator token or the read token whenever either is configured
(people's skeletons and camera views are nobody else's business); with neither configured,
which the settings allow on loopback only, they are open. Endpoints that change anything
(take control, enable gesture control, land now) need the operator token, and refuse every
request when no token is configured. ``GET /events`` streams are bounded: at most
``max_event_streams`` at once and ``max_event_streams_per_client`` from one address (429
beyond), so connections cannot multiply the work of every event. Every request passes the
``Host`` and ``Origin`` checks of :mod:`service.web_guard` first.

The stop needs no token: it only ever makes the drone safer (gesture control off, brake and
hold; it never cancels a land), and whoever sees the drone misbehave must be able to stop it
without looking for a token, as a put on the Zenoh stop key always could
(``docs/safety.md``). A stop from another site's page is refused all the same
(:mod:`service.web_guard` says why). The app is built by
:func:`create_app` around a running :class:`service.runtime.Service`, never at import.

Every handler is ``async``: it runs on the service's event loop, the one thread that may
touch the safety gate, the drone adapter's queue and the live event queues
(:mod:`service.runtime`). (Plain ``def`` handlers ran in a worker thread: with ``/events``
open and asyncio debug on, ``POST /control/stop`` raised there and answered 500.)

Errors have two shapes: ``{"detail": "<why>"}`` for 401, 404, 503, and for every 422
``{"detail": [{"loc": [...], "msg": "...", "type": "..."}]}`` (one entry per problem; the
request's own values are never echoed back). Request bodies over :data:`MAX_BODY_BYTES` are
refused with 413 ``Content Too Large`` (FastAPI's ``max_body_size``) while they are read.
"""

from __future__ import annotations

import asyncio
import hmac
import json
import math
from dataclasses import asdict
from typing import Annotated

from fastapi import APIRouter, Depends, FastAPI, Header, HTTPException, Path, Query, Request
from fastapi.exception_handlers import http_exception_handler
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse, RedirectResponse, Response, StreamingResponse
from fastapi.staticfiles import StaticFiles
from pydantic import AfterValidator, BaseModel, ConfigDict, Field, StrictBool
from starlette.background import BackgroundTask
from starlette.exceptions import HTTPException as StarletteHTTPException

from contract.keys import USER_PATTERN, check_user
from contract.payload import decision_to_dict

from .console import ASSETS
from .runtime import Service
from .types import Action, Intent
from .web_guard import WebGuard

MAX_BODY_BYTES = 16 * 1024
"""Largest request body accepted (the biggest real one is ~80 bytes)."""
RECONNECT_MS = 1000  # how soon a browser's EventSource reconnects after the stream breaks

UserId = Annotated[str, Path(pattern=USER_PATTERN, description="tracked user id")]


class TakeControl(BaseModel):
    model_config = ConfigDict(extra="forbid")

    user: Annotated[str, Field(pattern=USER_PATTERN), AfterValidator(check_user)]


class GestureControl(BaseModel):
    model_config = ConfigDict(extra="forbid")

    enabled: StrictBool  # true or false: "yes", "on", 1 are refused


class ValidationProblem(BaseModel):
    """One thing wrong with a request (every 422 is ``{"detail": [ValidationProblem...]}``)."""

    loc: list[str | int]
    msg: str
    type: str


class ValidationErrorBody(BaseModel):
    detail: list[ValidationProblem]


class ErrorBody(BaseModel):
    """401, 404, 503: why, in one sentence."""

    detail: str


def _documented(*codes: int) -> dict[int | str, dict]:
    why = {
        401: "Missing or wrong token",
        404: "Not found",
        429: "Too many event streams",
        503: "No control token configured",
    }
    return {code: {"model": ErrorBody, "description": why[code]} for code in codes}


async def _http_error(request: Request, error: Exception) -> Response:
    """FastAPI answers a body it cannot even decode (not UTF-8) with a 400 of its own; it is
    a malformed request like any other: a 422 in the one shape."""
    assert isinstance(error, StarletteHTTPException)
    if error.status_code == 400:
        problem = {"loc": ["body"], "msg": str(error.detail), "type": "body_invalid"}
        return JSONResponse({"detail": [problem]}, status_code=422)
    return await http_exception_handler(request, error)


def _validation_error(request: Request, error: Exception) -> JSONResponse:
    """Every 422 in one shape, without the request's values (no ``input``, no ``ctx``)."""
    assert isinstance(error, RequestValidationError)
    problems = [
        {"loc": list(e.get("loc", ())), "msg": str(e.get("msg", "")), "type": e.get("type", "")}
        for e in error.errors()
    ]
    return JSONResponse({"detail": problems}, status_code=422)


async def _service(request: Request) -> Service:
    return request.app.state.service


ServiceDep = Annotated[Service, Depends(_service)]


def _bearer_is(authorization: str | None, *expected: str | None) -> bool:
    """Whether the header carries one of the ``expected`` tokens (compared in constant time)."""
    scheme, _, given = (authorization or "").partition(" ")
    if scheme.lower() != "bearer":
        return False
    matches = [hmac.compare_digest(given.encode(), e.encode()) for e in expected if e]
    return any(matches)


async def require_token(
    service: ServiceDep, authorization: Annotated[str | None, Header()] = None
) -> str:
    expected = service.settings.token
    if not expected:
        raise HTTPException(503, "no control token is configured: control is disabled")
    if not _bearer_is(authorization, expected):
        raise HTTPException(401, "missing or wrong bearer token", {"WWW-Authenticate": "Bearer"})
    return "rest"


async def require_reader(
    service: ServiceDep, authorization: Annotated[str | None, Header()] = None
) -> None:
    """The operator or the read token, whenever either is configured (module docstring)."""
    s = service.settings
    if (s.token or s.read_token) and not _bearer_is(authorization, s.token, s.read_token):
        raise HTTPException(
            401, "missing or wrong bearer token (the read or the operator token)",
            {"WWW-Authenticate": "Bearer"},
        )  # fmt: skip


Operator = Annotated[str, Depends(require_token)]


async def _client(x_pantomime_client: Annotated[str | None, Header()] = None) -> str:
    """Who pressed it, for the command log: ``"console"`` (the operator's page says so in a
    header) or ``"rest"``. A label only: it grants nothing."""
    return "console" if x_pantomime_client == "console" else "rest"


Client = Annotated[str, Depends(_client)]

public = APIRouter(tags=["read"])
read = APIRouter(tags=["read"], dependencies=[Depends(require_reader)], responses=_documented(401))
control = APIRouter(prefix="/control", tags=["control"], responses=_documented(401, 503))


@public.get("/health")
async def health(service: ServiceDep) -> dict:
    drone = service.drone
    return {
        "status": "ok",
        "users": len(service.hub.users()),
        "drone": "none" if drone is None else ("connected" if drone.state.connected else "lost"),
    }


@read.get("/metrics")
async def metrics(service: ServiceDep) -> dict:
    return service.metrics()


@read.get("/users")
async def users(service: ServiceDep) -> list[str]:
    return service.hub.users()


@read.get("/behaviour")
async def behaviour_overall(service: ServiceDep) -> dict:
    """The controlling user's current behaviour, and every user's."""
    everyone = {}
    for user in service.hub.users():
        decision = service.hub.current(user)
        if decision is not None:
            everyone[user] = decision_to_dict(user, decision, service.hub.user_position(user))
    controller = service.gate.controller
    return {"controller": controller, "current": everyone.get(controller or ""), "users": everyone}


@read.get("/behaviour/{user}", responses=_documented(404))
async def behaviour_of(user: UserId, service: ServiceDep) -> dict:
    decision = service.hub.current(user)
    if decision is None:
        raise HTTPException(404, f"no decision yet for user {user!r}")
    return decision_to_dict(user, decision, service.hub.user_position(user))


@read.get("/history/{user}", responses=_documented(404))
async def history(
    user: UserId, service: ServiceDep, limit: Annotated[int, Query(ge=1, le=200)] = 50
) -> list[dict]:
    if user not in service.hub.users():
        raise HTTPException(404, f"user {user!r} is not tracked")
    return [decision_to_dict(user, d) for d in service.hub.history(user)[-limit:]]


@read.get("/drone", responses=_documented(404))
async def drone(service: ServiceDep) -> dict:
    if service.drone is None:
        raise HTTPException(404, "no vehicle is configured (drone_url is empty)")
    return asdict(service.drone.state)


@read.get("/commands")
async def commands(service: ServiceDep) -> dict:
    """Intents the service decided on, and what the drone made of each."""
    sent = [asdict(c) for c in service.drone.commands] if service.drone is not None else []
    return {"intents": list(service.intents), "commands": sent}


@read.get(
    "/view/{user}",
    responses={200: {"content": {"image/jpeg": {}}}, **_documented(404)},
    response_class=Response,
)
async def view(user: UserId, service: ServiceDep) -> Response:
    """The newest annotated camera frame a tracker put for ``user`` (JPEG)."""
    latest = service.view(user)
    if latest is None:
        raise HTTPException(404, f"no annotated frame from a tracker for user {user!r}")
    sequence, jpeg = latest
    headers = {"Cache-Control": "no-store", "X-Sequence": str(sequence)}
    return Response(jpeg, media_type="image/jpeg", headers=headers)


def _sse(event: dict) -> str:
    """One server-sent event. JSON has no NaN or infinity (a browser's ``JSON.parse``
    refuses them, and telemetry has them: PX4 reports an unknown battery as NaN), so a
    non-finite number goes out as ``null``."""
    try:
        data = json.dumps(event, default=str, allow_nan=False)
    except ValueError:
        data = json.dumps(_finite(event), default=str, allow_nan=False)
    return f"event: {event['type']}\ndata: {data}\n\n"


def _finite(value: object) -> object:
    """``value`` with every non-finite float replaced by None (dicts, lists, tuples)."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {k: _finite(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_finite(v) for v in value]
    return value


@read.get("/events", responses=_documented(429))
async def events(request: Request, service: ServiceDep) -> StreamingResponse:
    """Server-sent events, live: first a ``hello`` (the state to start from), then
    decisions, intents, refusals, commands, status, skeletons and views
    (:mod:`service.runtime` lists them; ``docs/console.md`` their fields). At most
    ``max_event_streams`` at once, ``max_event_streams_per_client`` from one address."""
    client = request.client.host if request.client is not None else ""
    streams: dict[str, int] = request.app.state.event_streams
    s = service.settings
    if sum(streams.values()) >= s.max_event_streams or (
        streams.get(client, 0) >= s.max_event_streams_per_client
    ):
        raise HTTPException(429, "too many event streams open", {"Retry-After": "5"})
    streams[client] = streams.get(client, 0) + 1
    queue = service.listen()
    still_open = [True]

    def closed() -> None:  # from the stream's end, or after the response (a disconnect
        if still_open[0]:  # before the stream began never runs the stream's own finally)
            still_open[0] = False
            service.unlisten(queue)
            streams[client] -= 1
            if not streams[client]:
                del streams[client]

    async def stream():
        try:
            yield f"retry: {RECONNECT_MS}\n\n"
            yield _sse(service.snapshot())
            while not await request.is_disconnected():
                try:
                    event = await asyncio.wait_for(queue.get(), timeout=1.0)
                except TimeoutError:
                    yield ": keep-alive\n\n"
                    continue
                if event is None:  # the service is shutting down
                    break
                yield _sse(event)
        finally:
            closed()

    return StreamingResponse(
        stream(), media_type="text/event-stream", background=BackgroundTask(closed)
    )


@control.get("", responses={401: {}, 503: {}}, dependencies=[Depends(require_reader)])
async def control_state(service: ServiceDep) -> dict:
    return _control(service)


def _control(service: Service) -> dict:
    return {"gesture_control": service.gate.enabled, "controller": service.gate.controller}


@control.post("/take")
async def take_control(body: TakeControl, service: ServiceDep, _: Operator) -> dict:
    service.gate.take_control(body.user)
    return _control(service)


@control.post("/release")
async def release_control(service: ServiceDep, _: Operator) -> dict:
    service.gate.release()
    return _control(service)


@control.post("/gestures")
async def gesture_control(body: GestureControl, service: ServiceDep, _: Operator) -> dict:
    service.gate.enable(body.enabled)
    return _control(service)


@control.post("/stop")
async def stop(service: ServiceDep, client: Client) -> dict:
    """Stop (no token needed): gesture control off, the drone brakes and holds where it is;
    a land under way goes on (nothing cancels a land)."""
    return asdict(service.stop(client))


@control.post("/land")
async def land_now(service: ServiceDep, _: Operator, client: Client) -> dict:
    service.gate.enable(False)
    intent = Intent(Action.LAND, source=client, reason=f"land now ({client})")
    service.request(intent)
    return asdict(intent)


def create_app(service: Service) -> FastAPI:
    app = FastAPI(
        title="pantomime",
        description="Fly a drone by miming its behaviour: current behaviours, drone, control.",
        version="1",
        max_body_size=MAX_BODY_BYTES,
        responses={
            400: {"model": ErrorBody, "description": "Host not served (service.web_guard)"},
            403: {"model": ErrorBody, "description": "Cross-origin request refused"},
            413: {"description": "Content Too Large (plain text)"},
            422: {"model": ValidationErrorBody, "description": "Validation Error"},
        },
    )
    app.add_exception_handler(RequestValidationError, _validation_error)
    app.add_exception_handler(StarletteHTTPException, _http_error)
    app.state.service = service
    app.state.event_streams = {}  # client address -> open /events streams
    app.include_router(public)
    app.include_router(read)
    app.include_router(control)

    @app.get("/", include_in_schema=False)
    async def home() -> RedirectResponse:
        return RedirectResponse("/console/")

    app.mount("/console", StaticFiles(directory=ASSETS, html=True), name="console")
    settings = service.settings
    app.add_middleware(
        WebGuard, allowed_hosts=settings.allowed_hosts, allowed_origins=settings.allowed_origins
    )
    return app
