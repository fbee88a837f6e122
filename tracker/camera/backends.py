"""The backends a user picks with ``--backend``: ``blazepose`` (default where installed),
``thesis``, ``flat``.

* ``blazepose``: MediaPipe Pose in its own environment (:mod:`tracker.camera.blazepose`),
  made by ``make install`` (or ``make blazepose``). It finds a person anywhere in the frame,
  needs no dataset, and is the default wherever that environment exists.
* ``thesis``: the seed's method: the image front end and the thesis's pose model
  (:mod:`tracker.thesis`, ``make_estimator(intrinsics, model) -> PoseEstimator``). It
  needs the pose model file that ``pantomime track train`` builds from MSRC-12.
* ``flat``: the front end and :class:`~tracker.camera.flat_pose.FlatPoseEstimator` (a
  fixed body model; the reference the thesis backend falls back to, saying so, when the
  :mod:`tracker.thesis` package itself is missing).

Everything a backend needs is checked when it is built (:func:`make_backend`: the
BlazePose worker started, the thesis model loaded), so a missing piece is said before a
source or a network session is opened, with the command that fixes it.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from dataclasses import dataclass

from ..body import CameraIntrinsics
from .estimator import PoseEstimator
from .flat_pose import FlatPoseEstimator
from .pipeline import Backend, FrontEndBackend

BACKENDS = ("blazepose", "thesis", "flat")
AUTO = "auto"  # blazepose where its environment is installed, else thesis
THESIS_MODULE = "tracker.thesis"
ARM_LOST_AFTER_S = 0.2


class BackendUnavailable(RuntimeError):
    """A backend cannot run here; the message names the one command that fixes it."""


@dataclass(frozen=True)
class BackendChoice:
    """A built backend and, when it differs from what was asked, why."""

    backend: Backend
    note: str = ""


@dataclass(frozen=True)
class BackendOptions:
    """What the command line says about the camera and the models.

    ``focal`` (pixels) or ``fov`` (degrees across the longer side) give the intrinsics
    (:func:`~tracker.camera.pipeline.intrinsics_for`); ``blazepose_model`` is
    lite, full or heavy; ``thesis_model`` the thesis pose model file (None: the default
    path); ``min_face`` the smallest face (pixels) the thesis front end looks for.
    """

    focal: float | None = None
    fov: float | None = None
    blazepose_model: str = "full"
    thesis_model: str | None = None
    min_face: float | None = None


def blazepose_installed() -> bool:
    """Whether BlazePose's environment exists (``make install`` / ``make blazepose``)."""
    from .blazepose import BlazePoseUnavailable, find_python

    try:
        find_python()
    except BlazePoseUnavailable:
        return False
    return True


def resolve(name: str) -> str:
    """The backend ``name`` stands for: ``auto`` is blazepose where installed, else thesis."""
    if name == AUTO:
        return "blazepose" if blazepose_installed() else "thesis"
    if name not in BACKENDS:
        raise ValueError(f"unknown backend {name!r}; pick one of {', '.join(BACKENDS)}")
    return name


def estimator_factory(
    name: str, model: str | None = None
) -> tuple[Callable[[CameraIntrinsics], PoseEstimator], str]:
    """``make(intrinsics) -> PoseEstimator`` for ``thesis`` or ``flat``, and a note.

    The thesis model file is loaded here, once: a missing or damaged file is a
    :class:`BackendUnavailable` saying how to build it. ``thesis`` falls back to the flat
    stand-in, with a note saying so, when :mod:`tracker.thesis` itself is not installed.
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
    try:
        loaded = thesis.load_model(model)
    except thesis.ModelFileError as error:
        raise BackendUnavailable(
            f"the thesis backend needs its pose model: {error}. Run `pantomime track train` "
            "once (about 1.5 min, from MSRC-12), or leave out --backend thesis to use "
            "BlazePose (`make blazepose`)"
        ) from None

    def make_thesis(intrinsics: CameraIntrinsics) -> PoseEstimator:
        # An arm is reported only while its hand is said (0.2 s of coasting through a
        # missed frame or two): the front end says "hand lost" rather than a wrong hand,
        # and the filter's guess must not put it back (docs/tracker.md).
        return make(intrinsics, loaded, arm_lost_after=ARM_LOST_AFTER_S)

    return make_thesis, ""


def make_backend(name: str, options: BackendOptions | None = None) -> BackendChoice:
    """The backend called ``name`` (one of :data:`BACKENDS`, or :data:`AUTO`), ready to run.

    Raises ValueError for an unknown name and :class:`BackendUnavailable` (BlazePose's
    environment or model missing, the thesis model missing) with the fix in its message.
    """
    options = options or BackendOptions()
    asked = name
    name = resolve(name)
    if name == "blazepose":
        from .blazepose import BlazePoseBackend, BlazePoseUnavailable

        try:
            blazepose = BlazePoseBackend(
                focal=options.focal, fov=options.fov, model=options.blazepose_model
            )
            blazepose.start()  # MediaPipe loads now: a broken environment is said first
        except BlazePoseUnavailable as error:
            raise BackendUnavailable(str(error)) from None
        return BackendChoice(blazepose)
    try:
        make, note = estimator_factory(name, options.thesis_model)
    except BackendUnavailable as error:
        if asked == AUTO:
            raise BackendUnavailable(
                "no tracker backend is installed here: run `make blazepose` (MediaPipe's "
                "BlazePose, the default backend, in .venv-blazepose; `make install` does it "
                f"too). The thesis backend is not ready either: {error}"
            ) from None
        raise
    if asked == AUTO:
        note = "; ".join(
            n for n in ("BlazePose is not installed (`make blazepose`): using the thesis "
                        "backend", note) if n
        )  # fmt: skip
    front_end = None
    if options.min_face is not None:
        from .face import FaceDetector, FaceTracker
        from .front_end import FrontEnd

        front_end = FrontEnd(FaceTracker(FaceDetector(min_face=options.min_face)))
    backend = FrontEndBackend(name, make, front_end, focal=options.focal, fov=options.fov)
    return BackendChoice(backend, note)
