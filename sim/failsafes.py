"""The land detector and the failsafes of the simulated autopilot, PX4-like.

Land detector (:class:`LandDetector`): in the air once the airframe has left the ground by
more than 0.15 m; landed again after ``detect_s`` of ground contact with a vertical speed
under 0.5 m/s.

Failsafes (:class:`FailsafeMonitor`), checked every control step; each asks the mode machine
for an action (``"hold"``, ``"land"``, ``"rtl"`` or ``"none"``: warn only), once per event:

* ground-station link (``NAV_DLL_ACT``): no GCS heartbeat for :data:`GCS_HEARD_S` plus
  ``gcs_loss_timeout_s`` link seconds after one was heard (PX4 counts a ground station as
  there until 2.5 s after its last heartbeat, then waits COM_DL_LOSS_T: measured on PX4
  SITL, the failsafe came 2-2.7 s later than COM_DL_LOSS_T after the service died);
* offboard setpoints (``COM_OBL_RC_ACT``): in offboard, none for ``offboard_loss_timeout_s``;
* geofence (``GF_ACTION``): outside ``geofence_radius`` / ``geofence_altitude`` of home;
* battery: a warning below ``battery_low``, a landing below ``battery_critical``.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

from .px4_types import AutopilotConfig, Severity

Say = Callable[[str, Severity], object]
GCS_HEARD_S = 2.5
"""How long after its last heartbeat a ground station still counts as there (PX4's
``telemetry_status`` HEARTBEAT_TIMEOUT_US) before COM_DL_LOSS_T starts."""


def inside_fence(
    config: AutopilotConfig,
    home: tuple[float, float, float],
    north: float,
    east: float,
    down: float,
) -> bool:
    """Whether a NED point is inside the geofence around ``home`` (no fence: always)."""
    if (
        config.geofence_radius is not None
        and math.hypot(north - home[0], east - home[1]) > config.geofence_radius
    ):
        return False
    return not (config.geofence_altitude is not None and home[2] - down > config.geofence_altitude)


class LandDetector:
    """Landed or in the air, from ground contact, height and vertical speed."""

    def __init__(self, detect_s: float = 0.5) -> None:
        self.detect_s = detect_s
        self.landed = True
        self.landed_at = 0.0
        self._contact_since: float | None = None

    def airborne(self) -> None:
        """Start in the air (a vehicle placed in flight by a test or a replay)."""
        self.landed, self._contact_since = False, None

    def update(self, now: float, on_ground: bool, height: float, vertical_speed: float) -> str:
        """Advance; return ``"takeoff"`` or ``"landing"`` when the state changes, else ``""``."""
        if self.landed:
            if not on_ground and height > 0.15:
                self.landed = False
                self._contact_since = None
                return "takeoff"
            return ""
        if not on_ground:
            self._contact_since = None
            return ""
        if self._contact_since is None:
            self._contact_since = now
        if now - self._contact_since > self.detect_s and abs(vertical_speed) < 0.5:
            self.landed, self.landed_at = True, now
            return "landing"
        return ""


@dataclass(frozen=True)
class FailsafeAction:
    """What a failsafe asks for: ``action`` and why; ``announce`` says it with PX4's
    "Failsafe activated" text (the battery landing has its own)."""

    action: str
    why: str
    announce: bool = True
    delayed: bool = False  # hold for COM_FAIL_ACT_T first (the ground-station loss)


class FailsafeMonitor:
    """Watch link, setpoints, fence and battery; report each new failsafe once.

    Parameters
    ----------
    say : callable
        Queues a STATUSTEXT ``(text, severity)``.
    """

    def __init__(self, say: Say):
        self.say = say
        self.gcs_lost = False
        self._gcs_last: float | None = None
        self._fence_breached = False
        self._battery_warned = False
        self._battery_landing = False

    def gcs_heartbeat(self, link_now: float) -> None:
        """A HEARTBEAT from a ground station arrived."""
        self._gcs_last = link_now
        if self.gcs_lost:
            self.gcs_lost = False
            self.say("GCS connection regained", Severity.INFO)

    def armed(self) -> None:
        """A new flight: the battery landing may happen again."""
        self._battery_landing = False

    def check(
        self,
        config: AutopilotConfig,
        link_now: float,
        flying: bool,
        offboard_since: float | None,
        position: tuple[float, float, float],
        home: tuple[float, float, float],
        battery: float,
    ) -> list[FailsafeAction]:
        """The failsafes that trip now.

        ``offboard_since`` is the link time of the last offboard setpoint while in offboard
        (``-inf`` if none came), None when not in offboard.
        """
        actions: list[FailsafeAction] = []
        if self._gcs_last is not None and not self.gcs_lost:
            if link_now - self._gcs_last > GCS_HEARD_S + config.gcs_loss_timeout_s:
                self.gcs_lost = True
                self.say("Connection to ground station lost", Severity.CRITICAL)
                if flying and config.gcs_loss_action != "none":
                    actions.append(
                        FailsafeAction(
                            config.gcs_loss_action, "no connection to ground station", delayed=True
                        )
                    )
        if not flying:
            return actions
        if (
            offboard_since is not None
            and link_now - offboard_since > config.offboard_loss_timeout_s
        ):
            actions.append(FailsafeAction(config.offboard_loss_action, "offboard setpoints lost"))
        inside = inside_fence(config, home, *position)
        if not inside and not self._fence_breached:
            self._fence_breached = True
            self.say("Geofence breached", Severity.CRITICAL)
            actions.append(FailsafeAction(config.geofence_action, "geofence breached"))
        elif inside:
            self._fence_breached = False
        if battery < config.battery_low and not self._battery_warned:
            self._battery_warned = True
            self.say("Low battery level! Return advised", Severity.WARNING)
        if battery < config.battery_critical and not self._battery_landing:
            self._battery_landing = True
            self.say("Critical battery level! Landing", Severity.CRITICAL)
            actions.append(FailsafeAction("land", "critical battery", announce=False))
        return actions
