"""Where the behaviour library comes from: the seeded synthetic set, or a recording folder.

A library is data: any folder of labelled flight recordings (``pantomime sim record``
writes one) replaces or extends the synthetic set without code.
"""

from __future__ import annotations

from pathlib import Path

from contract.fitted import shipped_rejection
from recogniser.model import BehaviourModel
from recogniser.pipeline import RecogniserConfig, fit_library
from recogniser.rejection import MimeRejection
from recogniser.synthetic_flights import synthetic_behaviours
from recogniser.track import JointTrack

SYNTHETIC = "synthetic"


def load_library(
    spec: str = SYNTHETIC, per_behaviour: int = 100, seed: int = 0
) -> list[JointTrack]:
    """``"synthetic"`` (seeded) or the path of recordings of labelled flights.

    Raises FileNotFoundError for a path that does not exist and ValueError for a flight
    without a label (a library must say which behaviour each flight is).
    """
    if spec == SYNTHETIC:
        return synthetic_behaviours(per_behaviour, random_state=seed)
    from tracker.load import load_any

    if not Path(spec).exists():
        raise FileNotFoundError(f"behaviour library {spec!r} is neither 'synthetic' nor a path")
    library = load_any(spec)
    if any(t.label is None for t in library):
        raise ValueError(f"{spec}: every flight of a behaviour library needs a label")
    return library


_SHIPPED = object()


def train(
    spec: str = SYNTHETIC,
    config: RecogniserConfig | None = None,
    seed: int = 0,
    rejection: MimeRejection | object | None = _SHIPPED,
) -> tuple[BehaviourModel, RecogniserConfig]:
    """Fit the recogniser on a library and return the stream's lean model, with its learnt
    rejection (default the shipped one, :func:`contract.fitted.shipped_rejection`; None for
    none), and its config."""
    pipeline, config = fit_library(load_library(spec, seed=seed), config)
    if rejection is _SHIPPED:
        rejection = shipped_rejection()
    return BehaviourModel.from_pipeline(pipeline).with_rejection(rejection), config  # type: ignore[arg-type]
