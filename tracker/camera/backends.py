"""The backends a user picks with ``--backend``: ``thesis`` (default), ``flat``, ``blazepose``.

* ``thesis``: the front end and the thesis's pose model. :mod:`tracker.thesis` provides it
  as ``make_estimator(intrinsics, model=None) -> PoseEstimator`` (``model``: the file
  ``pantomime track train`` wrote, None for its default). Until that package is installed,
  ``thesis`` runs the flat stand-in and says so (:attr:`BackendChoice.note`).
* ``flat``: the front end and :class:`~tracker.camera.flat_pose.FlatPoseEstimator`.
* ``blazepose``: MediaPipe Pose in its own environment (:mod:`tracker.camera.blazepose`).
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from dataclasses import dataclass

from ..body import CameraIntrinsics
from .estimator import PoseEstimator
from .flat_pose import FlatPoseEstimator
from .pipeline import Backend, FrontEndBackend

BACKENDS = ("thesis", "flat", "blazepose")
THESIS_MODULE = "tracker.thesis"


@dataclass(frozen=True)
class BackendChoice:
    """A built backend and, when it differs from what was asked, why."""

    backend: Backend
    note: str = ""


def estimator_factory(
    name: str, model: str | None = None
) -> tuple[Callable[[CameraIntrinsics], PoseEstimator], str]:
    """``make(intrinsics) -> PoseEstimator`` for ``thesis`` or ``flat``, and a note.

    ``thesis`` falls back to the flat stand-in, with a note saying so, when
    :mod:`tracker.thesis` (or its ``make_estimator``) is not installed.
    """
    if name == "flat":
        return FlatPoseEstimator, ""
    if name != "thesis":
        raise ValueError(f"no pose estimator {name!r}; pick thesis or flat")
    try:
        thesis = importlib.import_module(THESIS_MODULE)
        make = thesis.make_estimator
    except (ModuleNotFoundError, AttributeError) as error:
        note = (
            f"the thesis pose model is not available ({error}): using the flat stand-in estimator"
        )
        return FlatPoseEstimator, note

    def make_thesis(intrinsics: CameraIntrinsics) -> PoseEstimator:
        return make(intrinsics, model)

    return make_thesis, ""


def make_backend(name: str, focal: float | None = None, model: str | None = None) -> BackendChoice:
    """The backend called ``name`` (one of :data:`BACKENDS`).

    Raises ValueError for an unknown name and
    :class:`~tracker.camera.blazepose.BlazePoseUnavailable` when BlazePose's environment
    is missing.
    """
    if name == "blazepose":
        from .blazepose import BlazePoseBackend

        return BackendChoice(BlazePoseBackend(focal=focal))
    if name not in BACKENDS:
        raise ValueError(f"unknown backend {name!r}; pick one of {', '.join(BACKENDS)}")
    make, note = estimator_factory(name, model)
    return BackendChoice(FrontEndBackend(name, make, focal=focal), note)
