"""Fitted parameters on disk: the learnt rejection's file, read and written here, at the edge.

The numeric core holds a fitted :class:`recogniser.rejection.MimeRejection` as a plain mapping
(:meth:`~recogniser.rejection.MimeRejection.as_dict`, checked by
:meth:`~recogniser.rejection.MimeRejection.from_dict`) and does no I/O. This module turns that
mapping into a JSON file and back: the one shipped with pantomime,
``recogniser/data/rejection.json`` (written by ``python -m evaluation.fit_rejection --write``),
or a library's own. The file is laid out to be read: the metadata indented (format, the
command that wrote it, the threshold, the fit's summary, the feature names), each probe and
each tree array on a line of its own.

Errors: a missing file is ``FileNotFoundError``; a file that is not JSON, not of this layout,
of another format version, fitted on other features, or that does not reproduce its own
probes is a ``ValueError`` that names the file and the command that refits it.
"""

from __future__ import annotations

import json
from functools import cache
from importlib import resources
from pathlib import Path

import numpy as np

from recogniser.rejection import REFIT, MimeRejection

SHIPPED = "data/rejection.json"
"""The shipped parameters, inside the ``recogniser`` package."""


def shipped_path() -> Path:
    """Where the shipped parameters file is (inside the installed ``recogniser`` package)."""
    return Path(str(resources.files("recogniser").joinpath(SHIPPED)))


def load_rejection(path: Path | str | None = None) -> MimeRejection:
    """The fitted rejection in the file at ``path`` (default: the shipped one)."""
    where = Path(path) if path is not None else shipped_path()
    text = where.read_text()
    try:
        parameters = json.loads(text)
        return MimeRejection.from_dict(parameters)
    except (KeyError, TypeError, AttributeError, json.JSONDecodeError) as error:
        raise ValueError(
            f"{where}: not a rejection parameters file ({type(error).__name__}: {error}); "
            f"refit: {REFIT}"
        ) from None
    except ValueError as error:
        raise ValueError(f"{where}: {error}") from None


@cache
def shipped_rejection() -> MimeRejection:
    """The shipped rejection (:func:`load_rejection`), loaded once per process."""
    return load_rejection()


def save_rejection(
    rejection: MimeRejection,
    path: Path | str,
    probes: np.ndarray | None = None,
    probe_leaders=(),
) -> None:
    """Write ``rejection`` (with ``probes``: windows' features whose probabilities the file
    keeps for :func:`load_rejection` to check) to ``path``."""
    Path(path).write_text(layout(rejection.as_dict(probes, probe_leaders)))


def layout(parameters: dict) -> str:
    """The parameters as readable JSON (module docstring)."""

    def compact(value) -> str:
        return json.dumps(value, separators=(",", ":"), allow_nan=False)

    head = {k: v for k, v in parameters.items() if k not in ("probes", "behaviours")}
    lines = [json.dumps(head, indent=1, allow_nan=False)[:-2] + ","]
    lines.append(' "probes": [')
    lines.append(",\n".join(f"  {compact(p)}" for p in parameters["probes"]))
    lines.append(" ],")
    lines.append(' "behaviours": {')
    blocks = []
    for behaviour, trees in parameters["behaviours"].items():
        inner = ",\n".join(f"   {json.dumps(k)}: {compact(v)}" for k, v in trees.items())
        blocks.append(f"  {json.dumps(behaviour)}: {{\n{inner}\n  }}")
    lines.append(",\n".join(blocks))
    lines.append(" }")
    lines.append("}")
    return "\n".join(lines) + "\n"
