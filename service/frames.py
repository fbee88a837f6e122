"""The frames the service flies in, and the one conversion between them.

Three places matter, and on PX4 they are three different points (``docs/sim.md`` has the
measurements):

* **the local origin**: where the autopilot's estimator started; ``LOCAL_POSITION_NED`` is
  relative to it and it does not move while the autopilot runs;
* **home**: PX4 sets it at arming and lets it follow the vehicle while disarmed, so after a
  landing elsewhere the next flight's home is there; the relative altitude is measured
  from it;
* **the field origin**: the service's own fixed reference, by default the first home the
  vehicle reported to this service (or configured). The user's position (configured, or a
  tracker's ``user_ned``), the geofence and every target are north, east, down metres from
  it, in the **field frame**.

Targets go to the vehicle as WGS84 (latitude, longitude, altitude AMSL) converted with the
field origin, and positions come back as WGS84 converted the same way
(:class:`FieldFrame`). The local frame is shown, never used to aim anything: a target
computed in it and converted with home flew a second flight's summon 6.7 m past the user on
PX4.

Over the few tens of metres of a pantomime flight the earth is flat to well under a
centimetre: ``n`` metres north are ``n / R`` radians of latitude, ``e`` metres east
``e / (R cos lat)`` radians of longitude, ``R`` the WGS84 equatorial radius.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

EARTH_RADIUS_M = 6378137.0  # WGS84 equatorial radius

Geo = tuple[float, float, float]
"""Latitude, longitude (degrees), altitude AMSL (metres)."""
Ned = tuple[float, float, float]
"""North, east, down (metres)."""


def ned_to_global(origin: Geo, ned: Ned) -> Geo:
    """The WGS84 point ``ned`` metres from ``origin`` (flat earth).

    >>> ned_to_global((47.0, 8.0, 500.0), (0.0, 0.0, -3.0))
    (47.0, 8.0, 503.0)
    """
    lat, lon, alt = origin
    north, east, down = ned
    return (
        lat + math.degrees(north / EARTH_RADIUS_M),
        lon + math.degrees(east / (EARTH_RADIUS_M * math.cos(math.radians(lat)))),
        alt - down,
    )


def global_to_ned(origin: Geo, point: Geo) -> Ned:
    """The inverse of :func:`ned_to_global`: ``point`` as metres from ``origin``."""
    lat0, lon0, alt0 = origin
    lat, lon, alt = point
    return (
        math.radians(lat - lat0) * EARTH_RADIUS_M,
        math.radians(lon - lon0) * EARTH_RADIUS_M * math.cos(math.radians(lat0)),
        alt0 - alt,
    )


@dataclass(frozen=True)
class FieldFrame:
    """North, east, down metres from a fixed WGS84 ``origin`` (the field origin).

    >>> field = FieldFrame((47.3977434, 8.5455942, 489.4))
    >>> [round(c, 6) for c in field.to_ned(field.to_global((8.0, -2.0, -3.0)))]
    [8.0, -2.0, -3.0]
    """

    origin: Geo

    def __post_init__(self) -> None:
        lat, lon = self.origin[0], self.origin[1]
        finite = all(math.isfinite(c) for c in self.origin)
        if len(self.origin) != 3 or not (finite and -90 < lat < 90 and -180 <= lon <= 180):
            raise ValueError(
                f"a field origin is (latitude, longitude, altitude), not {self.origin}"
            )

    def to_global(self, ned: Ned) -> Geo:
        return ned_to_global(self.origin, ned)

    def to_ned(self, point: Geo) -> Ned:
        return global_to_ned(self.origin, point)
