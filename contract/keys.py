"""Every Zenoh key expression pantomime uses, in one place (style rule 4).

==================================  =========================================================
``pantomime/<user>/joints``         a tracker publishes joint frames (:mod:`contract.payload`)
``pantomime/<user>/behaviour``      the service publishes every behaviour decision
``pantomime/<user>/behaviour`` get  a queryable answers with the user's current decision
``pantomime/*/behaviour`` get       ... or every tracked user's
``pantomime/control/stop``          any put here stops the drone (hover, gesture control off)
``pantomime/<user>/view``           optional: a tracker's annotated camera frame, one JPEG
                                    (the raw bytes, at most :data:`MAX_VIEW_BYTES`), for
                                    the operator's console
==================================  =========================================================

``<user>`` is a single key chunk: letters, digits, ``_`` and ``-`` only, so that it can
never contain ``/``, ``*`` or ``$`` and widen a subscription.
"""

from __future__ import annotations

import re

PREFIX = "pantomime"
USER_PATTERN = r"^[A-Za-z0-9_-]{1,64}$"
"""A user id as a pattern for schemas (pydantic's regex engine: ``$`` is the very end)."""
_USER = re.compile(r"[A-Za-z0-9_-]{1,64}")  # always fullmatch: Python's "$" allows a final "\n"

ALL_JOINTS = f"{PREFIX}/*/joints"
ALL_BEHAVIOURS = f"{PREFIX}/*/behaviour"
ALL_VIEWS = f"{PREFIX}/*/view"
STOP = f"{PREFIX}/control/stop"

MAX_VIEW_BYTES = 1 << 20
"""The largest annotated frame a tracker may put on ``pantomime/<user>/view`` (1 MiB: a
640x480 JPEG at quality 80 is ~40 kB); the service drops larger ones."""
JPEG_MAGIC = b"\xff\xd8\xff"
"""How every JPEG starts (SOI then a marker): a view payload that does not is dropped."""


def check_user(user: str) -> str:
    """Return ``user`` if it is a valid user id, else raise ValueError."""
    if not isinstance(user, str) or not _USER.fullmatch(user) or user == "control":
        raise ValueError(
            f"user id {str(user)[:80]!r} must be 1-64 letters, digits, '_' or '-' "
            "(and not 'control')"
        )
    return user


def joints(user: str) -> str:
    return f"{PREFIX}/{check_user(user)}/joints"


def behaviour(user: str) -> str:
    return f"{PREFIX}/{check_user(user)}/behaviour"


def view(user: str) -> str:
    return f"{PREFIX}/{check_user(user)}/view"


def user_of(key: str) -> str | None:
    """The user chunk of ``pantomime/<user>/...``, or None if the key is not ours."""
    parts = str(key).split("/")
    if len(parts) != 3 or parts[0] != PREFIX:
        return None
    try:
        return check_user(parts[1])
    except ValueError:
        return None
