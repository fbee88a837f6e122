"""The service's one validated settings object: defaults, then a TOML file, then environment.

Environment variables are ``PANTOMIME_<FIELD>`` (e.g. ``PANTOMIME_TOKEN``,
``PANTOMIME_DRONE_URL``); list fields take JSON (``PANTOMIME_ZENOH_LISTEN='["tcp/..."]'``).
Precedence, lowest first: the defaults, the TOML file, the environment, explicit overrides
(command-line flags). Each layer is one pydantic-settings source, so a value given in the
environment always wins over the file, even when it equals the default.

Values are strict: a boolean is ``true`` or ``false`` (any case; in TOML a real boolean),
never ``"yes"``, ``"on"`` or ``1``, and no number may be NaN or infinite. Unknown keys in
the file are errors, not ignored (a misspelt safety setting must not fall back silently).

The REST server binds to localhost unless told otherwise. Without a token, endpoints that
change anything refuse every request.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any, Literal

from pydantic import BeforeValidator, Field, field_validator
from pydantic_settings import (
    BaseSettings,
    PydanticBaseSettingsSource,
    SettingsConfigDict,
    TomlConfigSettingsSource,
)


def _strict_bool(value: Any) -> Any:
    """``true`` / ``false`` only: a real boolean, or that word (any case) from the environment."""
    if isinstance(value, bool):
        return value
    if isinstance(value, str) and value.strip().lower() in ("true", "false"):
        return value.strip().lower() == "true"
    raise ValueError(f"must be true or false, got {value!r}")


StrictBool = Annotated[bool, BeforeValidator(_strict_bool)]
"""A boolean that accepts nothing but true and false (``"yes"``, ``"on"``, ``1`` refused)."""


class ServiceSettings(BaseSettings):
    """Everything ``pantomime serve`` needs; see ``docs/service.md`` for each field."""

    model_config = SettingsConfigDict(
        env_prefix="PANTOMIME_", extra="forbid", allow_inf_nan=False, validate_default=True
    )

    # REST
    host: str = "127.0.0.1"
    port: int = Field(8000, ge=0, le=65535)
    token: str | None = Field(None, min_length=8, description="bearer token for control")
    # Zenoh
    zenoh_mode: Literal["peer", "client", "router"] = "peer"
    zenoh_listen: list[str] = Field(default_factory=list)
    zenoh_connect: list[str] = Field(default_factory=list)
    # Recogniser
    library: str = "synthetic"
    max_users: int = Field(16, ge=1)
    # Drone (None: recognise only, fly nothing)
    drone_url: str | None = "udpin://0.0.0.0:14540"
    takeoff_height_m: float = Field(3.0, gt=0)
    orbit_radius_m: float = Field(2.0, gt=0)
    # Safety gates (docs/safety.md)
    gesture_control: StrictBool = False
    min_confidence: float = Field(0.8, ge=0, le=1)
    dwell_s: float = Field(0.2, ge=0)
    stall_s: float = Field(1.0, gt=0)
    max_height_m: float = Field(10.0, gt=0)
    geofence_radius_m: float = Field(20.0, gt=0)
    summon_stop_distance_m: float = Field(2.0, ge=0.5)
    user_position_ned: tuple[float, float, float] = (0.0, 0.0, 0.0)
    # The field frame's origin (latitude, longitude, altitude AMSL); None: the first home
    # the vehicle reports (service.frames)
    field_origin: tuple[float, float, float] | None = None

    @field_validator("drone_url", mode="before")
    @classmethod
    def _empty_url_is_no_vehicle(cls, value: Any) -> Any:
        return None if value == "" else value

    @classmethod
    def settings_customise_sources(
        cls,
        settings_cls: type[BaseSettings],
        init_settings: PydanticBaseSettingsSource,
        env_settings: PydanticBaseSettingsSource,
        dotenv_settings: PydanticBaseSettingsSource,
        file_secret_settings: PydanticBaseSettingsSource,
    ) -> tuple[PydanticBaseSettingsSource, ...]:
        # Highest priority first: explicit values, the environment, the TOML file (if any).
        sources: list[PydanticBaseSettingsSource] = [init_settings, env_settings]
        if settings_cls.model_config.get("toml_file") is not None:
            sources.append(TomlConfigSettingsSource(settings_cls))
        return tuple(sources)


def load_settings(path: str | Path | None = None, **overrides: Any) -> ServiceSettings:
    """Settings from an optional TOML file, then the environment, then keyword overrides.

    Raises
    ------
    OSError
        If ``path`` cannot be read.
    pydantic.ValidationError
        For a bad or unknown value, naming the field.
    """
    if path is None:
        return ServiceSettings(**overrides)
    path = Path(path)
    with open(path, "rb"):  # a missing or unreadable file is an error, never an empty one
        pass

    class FromFile(ServiceSettings):
        model_config = SettingsConfigDict(toml_file=path)

    FromFile.__name__ = FromFile.__qualname__ = "ServiceSettings"
    return FromFile(**overrides)
