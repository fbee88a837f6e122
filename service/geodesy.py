"""Flat-earth conversions between a vehicle's local NED offsets and WGS84 positions.

Over the few tens of metres a pantomime flight spans, the earth is flat to well under a
centimetre: a north offset of ``n`` metres is ``n / R`` radians of latitude, an east offset
``e / (R cos lat)`` radians of longitude, with ``R`` the WGS84 equatorial radius.
"""

from __future__ import annotations

import math

EARTH_RADIUS_M = 6378137.0  # WGS84 equatorial radius


def ned_to_global(
    home: tuple[float, float, float], ned: tuple[float, float, float]
) -> tuple[float, float, float]:
    """(lat, lon, altitude AMSL) of a point ``ned`` metres from ``home`` (flat earth).

    >>> lat, lon, alt = ned_to_global((47.0, 8.0, 500.0), (0.0, 0.0, -3.0))
    >>> (lat, lon, alt)
    (47.0, 8.0, 503.0)
    """
    lat, lon, alt = home
    north, east, down = ned
    return (
        lat + math.degrees(north / EARTH_RADIUS_M),
        lon + math.degrees(east / (EARTH_RADIUS_M * math.cos(math.radians(lat)))),
        alt - down,
    )


def global_to_ned(
    home: tuple[float, float, float], point: tuple[float, float, float]
) -> tuple[float, float, float]:
    """The inverse of :func:`ned_to_global`."""
    lat0, lon0, alt0 = home
    lat, lon, alt = point
    return (
        math.radians(lat - lat0) * EARTH_RADIUS_M,
        math.radians(lon - lon0) * EARTH_RADIUS_M * math.cos(math.radians(lat0)),
        alt0 - alt,
    )
