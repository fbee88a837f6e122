"""How a pantomime process configures its Zenoh session: every tracker and the service alike.

Explicit endpoints and multicast scouting off (the default scouts out of the real
interface), following zenoh-python's examples: the config is set by path. ``zenoh`` is
imported when a config is made, so the rest of the contract stays importable without it.
"""

from __future__ import annotations

import json
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    import zenoh


def make_config(
    mode: str = "peer", listen: list[str] | None = None, connect: list[str] | None = None
) -> zenoh.Config:
    """A Zenoh config with explicit endpoints and multicast scouting off."""
    import zenoh

    config = zenoh.Config()
    config.insert_json5("mode", json.dumps(mode))
    config.insert_json5("scouting/multicast/enabled", "false")
    if listen:
        config.insert_json5("listen/endpoints", json.dumps(listen))
    if connect:
        config.insert_json5("connect/endpoints", json.dumps(connect))
    return config
