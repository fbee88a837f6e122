"""The operator's console: a web page the service serves itself at ``/console/``.

Plain HTML, CSS and JavaScript modules in ``static/`` (no build step, no library, nothing
fetched from the internet: the page works on a field laptop with no connection). It reads
the live event stream (``GET /events``, :mod:`service.runtime` lists the events) and the
REST control endpoints (:mod:`service.api`); ``docs/console.md`` describes what it shows,
its stop policy and the update rates measured in a real browser.

``static/console.js`` owns the stream and the page's state, ``static/draw.js`` the
canvases (skeleton views, probability plot, field map), ``static/commands.js`` the command
log, ``static/control.js`` the buttons and keys.
"""

from pathlib import Path

ASSETS = Path(__file__).parent / "static"
"""The folder served at ``/console/``."""

__all__ = ["ASSETS"]
