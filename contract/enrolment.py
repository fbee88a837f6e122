"""A user's enrolled examples on disk (:mod:`recogniser.enrolment`): one JSON file a user.

``<folder>/<user>.json``::

    {"format": 1, "user": "alice", "length": 32,
     "examples": [{"behaviour": "hover", "reading": [[x, y, z], ...]}, ...]}

``reading`` is the normalised path the classifier projects (``length`` samples). A user name
is a Zenoh user key (:func:`contract.keys.check_user`), so a file name is always safe. A file
that is not of this layout, of another format or for another name than its file's is a
``ValueError`` naming the file.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from recogniser.enrolment import Examples

from .keys import check_user

FORMAT = 1


def path_of(folder: Path | str, user: str) -> Path:
    """Where ``user``'s examples are kept in ``folder``."""
    return Path(folder) / f"{check_user(user)}.json"


def save_examples(folder: Path | str, user: str, examples: Examples) -> Path:
    """Write ``user``'s examples into ``folder`` (made if missing); returns the file."""
    path = path_of(folder, user)
    path.parent.mkdir(parents=True, exist_ok=True)
    content = {
        "format": FORMAT,
        "user": user,
        "length": int(examples.readings.shape[1]),
        "examples": [
            {"behaviour": b, "reading": np.round(r, 6).tolist()}
            for b, r in zip(examples.behaviours, examples.readings, strict=True)
        ],
    }
    path.write_text(json.dumps(content, separators=(",", ":")) + "\n")
    return path


def load_examples(path: Path | str) -> tuple[str, Examples]:
    """The user and examples of one file."""
    path = Path(path)
    try:
        content = json.loads(path.read_text())
        if content.get("format") != FORMAT:
            raise ValueError(f"format {content.get('format')!r}, expected {FORMAT}")
        user = str(content["user"])
        if path.stem != user:
            raise ValueError(f"holds examples of {user!r}, not of {path.stem!r}")
        readings = np.array([e["reading"] for e in content["examples"]], dtype=float)
        behaviours = tuple(str(e["behaviour"]) for e in content["examples"])
        if readings.shape[1:] != (int(content["length"]), 3):
            raise ValueError(f"readings of shape {readings.shape[1:]}, expected (length, 3)")
        return user, Examples(readings, behaviours)
    except (KeyError, TypeError, IndexError, json.JSONDecodeError, ValueError) as error:
        raise ValueError(f"{path}: not an enrolment file ({error})") from None


def load_folder(folder: Path | str) -> dict[str, Examples]:
    """Every user's examples in ``folder`` (``*.json``), by user."""
    return dict(load_examples(p) for p in sorted(Path(folder).glob("*.json")))
