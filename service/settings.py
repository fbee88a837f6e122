"""The service's one validated settings object: defaults, then a TOML file, then environment.

Environment variables are ``PANTOMIME_<FIELD>`` (e.g. ``PANTOMIME_TOKEN``,
``PANTOMIME_DRONE_URL``); list fields take JSON (``PANTOMIME_ZENOH_LISTEN='["tcp/..."]'``).
Precedence, lowest first: the defaults, the TOML file, the environment, explicit overrides
(command-line flags). Each layer is one pydantic-settings source, so a value given in the
environment always wins over the file, even when it equals the default.

Values are strict: a boolean is ``true`` or ``false`` (any case; in TOML a real boolean),
never ``"yes"``, ``"on"`` or ``1``, and no number may be NaN or infinite. Unknown keys in
the file are errors, not ignored (a misspelt safety setting must not fall back silently).

Everything listens on loopback unless told otherwise (REST ``127.0.0.1``, Zenoh
``tcp/127.0.0.1:7447``, MAVSDK ``udpin://127.0.0.1:14540``). Opening any of them to a network
needs credentials, and the settings refuse to load without them:

* Zenoh beyond loopback needs ``zenoh_users_file`` (who may connect) and the tracker logins
  with the people each may publish (``zenoh_trackers = {cam1 = ["alice"]}``):
  :class:`contract.session.AccessPolicy` says what each may do;
* REST beyond loopback needs ``token``;
* MAVLink beyond loopback needs ``vehicle_signing_key`` (MAVLink 2 signing, checked both
  ways: :mod:`service.mavlink_gate`) or ``vehicle_network_trusted = true``: without signing,
  anyone who can send to that port can pose as the vehicle, so only on a link you trust (a
  radio link, a private network).

Without a token, endpoints that change anything refuse every request.

The recogniser's settings are the ``[recogniser]`` table of the file (or
``PANTOMIME_RECOGNISER`` as JSON): a :class:`recogniser.config.RecogniserConfig`, checked when
the settings load. Its vote and dwell are the one confidence and dwell mechanism between a
person and the drone; the safety gate has none of its own.
"""

from __future__ import annotations

import ipaddress
from pathlib import Path
from typing import Annotated, Any, Literal
from urllib.parse import urlsplit

from pydantic import BeforeValidator, Field, SecretStr, field_validator, model_validator
from pydantic_settings import (
    BaseSettings,
    PydanticBaseSettingsSource,
    SettingsConfigDict,
    TomlConfigSettingsSource,
)

from contract.session import MIN_PASSWORD, AccessPolicy, Credentials, check_listen, owner_of
from contract.signing import parse_key
from recogniser.config import RecogniserConfig

from .vehicle_link import VehicleIdentity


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
    # Reads (every GET but /health and the console's files) need the operator token or this
    # one whenever either is set; with neither (loopback only) they are open.
    read_token: str | None = Field(None, min_length=8, description="bearer token for reads")
    allowed_hosts: list[str] = Field(default_factory=list)  # Host names besides our own
    allowed_origins: list[str] = Field(default_factory=list)  # another origin's console
    max_event_streams: int = Field(32, ge=1)  # open GET /events at once...
    max_event_streams_per_client: int = Field(4, ge=1)  # ... and from one address
    # Zenoh
    zenoh_mode: Literal["peer", "client", "router"] = "peer"
    zenoh_listen: list[str] = Field(default_factory=lambda: ["tcp/127.0.0.1:7447"])
    zenoh_connect: list[str] = Field(default_factory=list)
    # Who may fly (contract.session): this service's own Zenoh credentials (to join a router
    # that asks), and, when it listens, who may connect and what each may do.
    zenoh_user: str | None = None
    zenoh_password: SecretStr | None = Field(None, min_length=MIN_PASSWORD)
    zenoh_users_file: Path | None = None
    # login -> the people it serves / may publish (contract.session.AccessPolicy); a bare
    # service login serves everyone. Default services: [zenoh_user].
    zenoh_services: dict[str, list[str]] | list[str] = Field(default_factory=list)
    zenoh_trackers: dict[str, list[str]] | list[str] = Field(default_factory=dict)
    zenoh_stop: list[str] | None = None  # None: every authenticated user may stop
    # Recogniser
    library: str = "synthetic"
    enrolments: Path | None = None  # a folder of <user>.json (pantomime enrol), optional
    max_users: int = Field(16, ge=1)
    # Users one tracker login may hold at once (service.hub); with zenoh_trackers known
    max_users_per_tracker: int = Field(8, ge=1)
    recogniser: RecogniserConfig = Field(default_factory=RecogniserConfig)
    # Drone (None: recognise only, fly nothing)
    drone_url: str | None = "udpin://127.0.0.1:14540"
    vehicle_network_trusted: StrictBool = False  # needed to listen for MAVLink beyond loopback
    # Which vehicle the service locks on to (system None: 1; component None: any), and MAVLink 2
    # signing: 64 hex digits (PANTOMIME_VEHICLE_SIGNING_KEY); then the vehicle's unsigned
    # messages are refused unless vehicle_accept_unsigned (an autopilot that signs nothing)
    vehicle_system_id: int | None = Field(None, ge=1, le=255)
    vehicle_component_id: int | None = Field(None, ge=1, le=255)
    vehicle_signing_key: SecretStr | None = None
    vehicle_accept_unsigned: StrictBool = False
    # What the autopilot does when it loses the service, set at connect (PX4 NAV_DLL_ACT,
    # COM_DL_LOSS_T): "land" (PX4 holds COM_FAIL_ACT_T first), "hold", "return", or "off"
    # (leave the vehicle's own setting)
    vehicle_link_loss_action: Literal["land", "hold", "return", "off"] = "land"
    vehicle_link_loss_s: int = Field(5, ge=1, le=300)
    # PX4's COM_FAIL_ACT_T, the Hold before the action: 0, because PX4's Hold does not brake
    # a reposition (a summon) already under way (docs/safety.md, measured on PX4 SITL)
    vehicle_link_loss_hold_s: float = Field(0.0, ge=0.0, le=25.0)
    takeoff_height_m: float = Field(3.0, gt=0)
    orbit_radius_m: float = Field(2.0, gt=0)
    # Safety gates (docs/safety.md)
    gesture_control: StrictBool = False
    stall_s: float = Field(1.0, gt=0)
    max_height_m: float = Field(10.0, gt=0)
    geofence_radius_m: float = Field(20.0, gt=0)
    safety_distance_m: float = Field(2.0, gt=0)  # never nearer the user (docs/safety.md)
    summon_stop_distance_m: float = Field(3.5, ge=0.5)  # at least safety_distance_m
    user_position_ned: tuple[float, float, float] = (0.0, 0.0, 0.0)
    # The field frame's origin (latitude, longitude, altitude AMSL); None: the first home
    # the vehicle reports (service.frames)
    field_origin: tuple[float, float, float] | None = None

    @field_validator("drone_url", mode="before")
    @classmethod
    def _empty_url_is_no_vehicle(cls, value: Any) -> Any:
        return None if value == "" else value

    @model_validator(mode="after")
    def _nothing_open_without_credentials(self) -> ServiceSettings:
        if self.summon_stop_distance_m < self.safety_distance_m:
            raise ValueError(
                f"summon_stop_distance_m ({self.summon_stop_distance_m}) must be at least "
                f"safety_distance_m ({self.safety_distance_m})"
            )
        if (self.zenoh_user is None) != (self.zenoh_password is None):
            raise ValueError("zenoh_user and zenoh_password go together")
        check_listen(self.zenoh_listen, self.zenoh_policy())
        if self.read_token is not None and self.read_token == self.token:
            raise ValueError("read_token must differ from token (a reader must not control)")
        if not _loopback_host(self.host) and not self.token:
            raise ValueError(
                f"refusing to serve REST on {self.host} without a token: set token "
                "(PANTOMIME_TOKEN, 8+ characters) or host = 127.0.0.1"
            )
        if self.vehicle_signing_key is not None:
            parse_key(self.vehicle_signing_key.get_secret_value())  # ValueError, key not shown
        signed = self.vehicle_signing_key is not None and not self.vehicle_accept_unsigned
        vehicle_host = _udpin_host(self.drone_url)
        if vehicle_host is not None and not _loopback_host(vehicle_host) and not signed:
            if not self.vehicle_network_trusted:
                raise ValueError(
                    f"refusing to listen for MAVLink on {vehicle_host} (drone_url "
                    f"{self.drone_url}): MAVLink is not authenticated, so anyone who can reach "
                    "that port could pose as the vehicle. Use udpin://127.0.0.1:PORT, set "
                    "vehicle_signing_key (MAVLink 2 signing), or set vehicle_network_trusted = "
                    "true on a link you trust."
                )
        return self

    def vehicle_identity(self) -> VehicleIdentity:
        """Which vehicle to lock on to, and the signing key (service.mavlink_gate)."""
        key = self.vehicle_signing_key
        return VehicleIdentity(
            self.vehicle_system_id,
            self.vehicle_component_id,
            parse_key(key.get_secret_value()) if key is not None else None,
            self.vehicle_accept_unsigned,
        )

    def vehicle_link_loss(self) -> tuple[str, int, float] | None:
        if self.vehicle_link_loss_action == "off":
            return None
        return (
            self.vehicle_link_loss_action,
            self.vehicle_link_loss_s,
            self.vehicle_link_loss_hold_s,
        )

    def zenoh_credentials(self) -> Credentials | None:
        """What this service authenticates with when it connects (None: nothing)."""
        if self.zenoh_user is None or self.zenoh_password is None:
            return None
        return Credentials(self.zenoh_user, self.zenoh_password.get_secret_value())

    def zenoh_policy(self) -> AccessPolicy | None:
        """Who may connect to this service's Zenoh session (None: no authentication)."""
        if self.zenoh_users_file is None:
            return None
        services = self.zenoh_services or ([self.zenoh_user] if self.zenoh_user else [])
        if not services:
            raise ValueError("with zenoh_users_file, name the service's users (zenoh_services)")
        stop = None if self.zenoh_stop is None else tuple(self.zenoh_stop)
        return AccessPolicy(self.zenoh_users_file, services, self.zenoh_trackers, stop)

    def tracker_of(self, user: str) -> str:
        """The tracker login(s) that may publish ``user`` (``""``: not known; everyone is
        then one pool for the hub's admission)."""
        if not isinstance(self.zenoh_trackers, dict):
            return ""
        return owner_of(self.zenoh_trackers, user)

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


def _loopback_host(host: str) -> bool:
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host.strip("[]")).is_loopback
    except ValueError:
        return False


def _udpin_host(url: str | None) -> str | None:
    """The address MAVSDK listens on for ``udpin://HOST:PORT`` (also the old ``udp://`` form
    and ``tcpin://``); None for a URL that does not listen (``udpout://``, serial)."""
    if url is None or urlsplit(url).scheme not in ("udpin", "udp", "tcpin"):
        return None
    return urlsplit(url).hostname or ""  # "udp://:14540": every interface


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
        model_config = SettingsConfigDict(toml_file=path, title="ServiceSettings")

    FromFile.__name__ = FromFile.__qualname__ = "ServiceSettings"
    return FromFile(**overrides)
