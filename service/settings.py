"""The service's one validated settings object: defaults, then a TOML file, then environment.

Environment variables are ``PANTOMIME_<FIELD>`` (e.g. ``PANTOMIME_TOKEN``,
``PANTOMIME_DRONE_URL``); list fields take JSON (``PANTOMIME_ZENOH_LISTEN='["tcp/..."]'``).
The REST server binds to localhost unless told otherwise. Without a token, endpoints that
change anything refuse every request.

The recogniser's settings are the ``[recogniser]`` table of the file (or
``PANTOMIME_RECOGNISER`` as JSON): a :class:`recogniser.config.RecogniserConfig`, checked when
the settings load. Its vote and dwell are the one confidence and dwell mechanism between a
person and the drone; the safety gate has none of its own.
"""

from __future__ import annotations

import tomllib
from pathlib import Path

from pydantic import Field
from pydantic_settings import BaseSettings, SettingsConfigDict

from recogniser.config import RecogniserConfig


class ServiceSettings(BaseSettings):
    """Everything ``pantomime serve`` needs; see ``docs/service.md`` for each field."""

    model_config = SettingsConfigDict(env_prefix="PANTOMIME_", extra="forbid")

    # REST
    host: str = "127.0.0.1"
    port: int = Field(8000, ge=0, le=65535)
    token: str | None = Field(None, min_length=8, description="bearer token for control")
    # Zenoh
    zenoh_mode: str = Field("peer", pattern="^(peer|client|router)$")
    zenoh_listen: list[str] = Field(default_factory=list)
    zenoh_connect: list[str] = Field(default_factory=list)
    # Recogniser
    library: str = "synthetic"
    max_users: int = Field(16, ge=1)
    recogniser: RecogniserConfig = Field(default_factory=RecogniserConfig)
    # Drone (None: recognise only, fly nothing)
    drone_url: str | None = "udpin://0.0.0.0:14540"
    takeoff_height_m: float = Field(3.0, gt=0)
    orbit_radius_m: float = Field(2.0, gt=0)
    # Safety gates (docs/safety.md)
    gesture_control: bool = False
    stall_s: float = Field(1.0, gt=0)
    max_height_m: float = Field(10.0, gt=0)
    geofence_radius_m: float = Field(20.0, gt=0)
    summon_stop_distance_m: float = Field(2.0, ge=0.5)
    user_position_ned: tuple[float, float, float] = (0.0, 0.0, 0.0)
    # The field frame's origin (latitude, longitude, altitude AMSL); None: the first home
    # the vehicle reports (service.frames)
    field_origin: tuple[float, float, float] | None = None


def load_settings(path: str | Path | None = None, **overrides) -> ServiceSettings:
    """Settings from an optional TOML file, then the environment, then keyword overrides."""
    values: dict = {}
    if path is not None:
        with open(path, "rb") as handle:
            values = tomllib.load(handle)
    # Explicit values (file, overrides) take precedence over the environment in pydantic-settings;
    # we want file < environment < overrides, so read the environment for the file's keys first.
    defaults = ServiceSettings.model_construct().model_dump()  # no environment read
    from_env = {k: v for k, v in ServiceSettings().model_dump().items() if v != defaults[k]}
    return ServiceSettings(**{**values, **from_env, **overrides})
