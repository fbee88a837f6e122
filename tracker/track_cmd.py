"""``pantomime track``: a camera in front of a person -> upper-body joint frames on Zenoh.

Examples (a service running with ``pantomime serve --zenoh-listen tcp/127.0.0.1:7447``)::

    pantomime track --camera 0 --connect tcp/127.0.0.1:7447
    pantomime track --video clip.mkv --backend blazepose --view out/clip.mp4 --connect ...
    pantomime track --images frames/ --save out/session --camera-pose 0,-3,-1.4,0,-5 ...
    pantomime track train ...       # builds the thesis pose model (tracker.thesis)

One person per tracker: frames go to ``pantomime/<user>/joints`` (:mod:`contract.keys`) in
the joint-frame payload (:mod:`contract.payload`), one per source frame. A frame with
nobody tracked has every joint ``null`` (the service reads "tracking lost"; joints are
never invented). With ``--camera-pose`` each tracked frame carries ``user_ned``. With
``--publish-view HZ`` the annotated frame also goes to ``pantomime/<user>/view`` as a JPEG,
at most HZ times a second, for the operator's console (dropped, never queued, when the link
is busy: the joints matter, a picture does not).

Timing: a camera is live (the newest frame is tracked, older ones dropped; stamps are the
monotonic clock at grab); a video or an image folder is replayed losslessly at its frame
rate times ``--speed`` (0: as fast as possible), stamped from this process's monotonic
clock at start plus the frame's time in the source, as ``pantomime publish`` does.

Errors in the options or the source (no such file, BlazePose's environment missing) are
one line, exit 2. :func:`track` is the callable behind it (tests, other programs).
"""

from __future__ import annotations

import argparse
import importlib
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from recogniser.joints import JOINTS

if TYPE_CHECKING:
    from contract.session import Credentials

    from .camera.camera_pose import CameraPose

TRAIN_MODULE = "tracker.thesis.train_cmd"
_STAGES = ("decode", "face", "skin", "hands", "pose")
_HAND_ROWS = [JOINTS.index("hand_left"), JOINTS.index("hand_right")]


@dataclass(frozen=True)
class TrackSettings:
    """Everything ``pantomime track`` is told; exactly one of camera, video, images."""

    camera: int | None = None
    video: str | None = None
    images: str | None = None
    backend: str = "auto"  # blazepose where installed, else thesis (tracker.camera.backends)
    user: str = "alice"
    connect: tuple[str, ...] = ()
    mode: str = "peer"
    save: str | None = None
    view: str | None = None
    publish_view: float = 0.0  # annotated JPEGs a second on pantomime/<user>/view (0: none)
    camera_pose: CameraPose | None = None
    focal: float | None = None
    fov: float | None = None  # degrees across the longer side (default: DEFAULT_FOV)
    model: str = "full"  # BlazePose's landmark model: lite, full or heavy
    thesis_model: str | None = None  # the thesis pose model file (None: the default path)
    min_face: float | None = None  # smallest face (px) the thesis front end looks for
    speed: float = 1.0
    images_fps: float = 30.0
    max_frames: int | None = None
    wait: float | None = None  # None: 10 s for a camera or a named --connect, else 0
    credentials: Credentials | None = None  # Zenoh user and password, if the service asks


@dataclass
class TrackSummary:
    """What a run did."""

    frames: int = 0  # frames tracked (gap frames included)
    tracked: int = 0  # frames with a person tracked
    hands: int = 0  # frames with at least one hand said (a tracked person's hands may be lost)
    published: int = 0
    out_of_order: int = 0  # frames not newer than the previous one (not published)
    camera_dropped: int = 0  # live frames replaced by newer ones before being tracked
    seconds: float = 0.0  # wall time
    stage_s: dict[str, float] = field(default_factory=dict)  # total seconds per stage
    recording: Path | None = None
    view_frames: int = 0
    views_published: int = 0
    note: str = ""
    backend: str = ""  # the backend that ran (``auto`` resolved)

    @property
    def fps(self) -> float:
        return self.frames / self.seconds if self.seconds > 0 else float("nan")


WAIT_S = 10.0  # seconds to reach the router and a subscriber, when waiting makes sense


def subscriber_wait(settings: TrackSettings, live: bool) -> float:
    """Seconds to wait for the router and a subscriber before the first frame.

    ``--wait`` if given; else 10 s for a live camera or when ``--connect`` names a service
    (a replay into it is lossless only once it has subscribed, which takes milliseconds when
    it is there), and 0 for a replay nobody was named for: it starts at once.
    """
    if settings.wait is not None:
        return float(settings.wait)
    return WAIT_S if live or settings.connect else 0.0


def backend_options(settings: TrackSettings):
    """The settings' :class:`~tracker.camera.backends.BackendOptions`."""
    from .camera.backends import BackendOptions

    return BackendOptions(
        focal=settings.focal,
        fov=settings.fov,
        blazepose_model=settings.model,
        thesis_model=settings.thesis_model,
        min_face=settings.min_face,
    )


def open_source(settings: TrackSettings):
    """The frame source the settings name; FileNotFoundError/ValueError if unusable."""
    from .camera.sources import CameraSource, ImageFolderSource, VideoSource, open_camera

    _check_one_source(settings)
    if settings.video is not None:
        return VideoSource(settings.video)
    if settings.images is not None:
        return ImageFolderSource(settings.images, settings.images_fps)
    index = int(settings.camera)  # type: ignore[arg-type]
    return CameraSource(lambda: open_camera(index))


def _check_one_source(settings: TrackSettings) -> None:
    chosen = [s is not None for s in (settings.camera, settings.video, settings.images)]
    if sum(chosen) != 1:
        raise ValueError("give exactly one source: --camera N, --video FILE or --images FOLDER")


def _check_save(folder: str | None) -> None:
    if folder is not None and Path(folder).exists():
        path = Path(folder)
        if not path.is_dir() or any(path.iterdir()):
            raise ValueError(f"--save {folder}: exists and is not an empty folder")


def track(
    settings: TrackSettings,
    session=None,
    on_frame: Callable | None = None,
    source=None,
    say: Callable[[str], None] | None = None,
    backend=None,
) -> TrackSummary:
    """Track the settings' source and publish every frame; return what happened.

    ``session``: an open Zenoh session to publish on (default: one opened from the
    settings; None and no endpoints still opens a peer session, as ``publish`` does).
    ``on_frame(tracked_frame)`` is called after each frame is published. ``source``
    replaces the settings' (tests give a stand-in camera). ``say(line)`` is told what the
    run waits for (the subscriber). ``backend``: a
    :class:`~tracker.camera.backends.BackendChoice` already built (``live`` builds it before
    the service starts); it is closed at the end. Ctrl-C ends the run cleanly.

    Otherwise the backend is built first (:func:`~tracker.camera.backends.make_backend`): a missing
    BlazePose environment or thesis model is a
    :class:`~tracker.camera.backends.BackendUnavailable` before any source or session.
    """
    from contract import keys
    from contract.payload import encode_frame

    from .camera.backends import make_backend
    from .camera.overlay import OverlayWriter, draw_overlay, encode_view
    from .camera.pipeline import track_frame
    from .publish import FramePacer, drain

    keys.check_user(settings.user)
    if not settings.speed >= 0:
        raise ValueError(f"--speed must be >= 0, got {settings.speed}")
    if not (settings.publish_view >= 0 and np.isfinite(settings.publish_view)):
        raise ValueError(f"--publish-view must be a rate >= 0, got {settings.publish_view}")
    _check_save(settings.save)
    if source is None:
        _check_one_source(settings)  # a typo in the options is said before MediaPipe loads
    choice = backend or make_backend(settings.backend, backend_options(settings))
    backend = choice.backend
    summary = TrackSummary(note=choice.note, backend=_describe(backend))
    try:
        source = source if source is not None else open_source(settings)
    except BaseException:
        backend.close()
        raise
    wait = subscriber_wait(settings, source.live)
    own_session = session is None
    if own_session:
        try:
            session = _open_session(settings, wait)
        except BaseException:
            source.close()
            backend.close()
            raise
    writer = OverlayWriter(settings.view, source.fps) if settings.view else None
    times: list[float] = []
    positions: list[np.ndarray] = []
    stage_s = dict.fromkeys(_STAGES, 0.0)
    publisher = _joints_publisher(session, settings.user, wait, say)
    viewer = _declare_view_publisher(session, settings)
    next_view = 0.0  # monotonic time the next annotated frame may go out
    origin = 0.0 if source.live else time.monotonic()
    last = -np.inf
    pose_of = settings.camera_pose

    def handle(frame) -> None:
        nonlocal last, next_view
        tracked = track_frame(frame, backend)
        summary.frames += 1
        for stage, seconds in tracked.timings.items():
            stage_s[stage] = stage_s.get(stage, 0.0) + seconds
        stamp = origin + frame.stamp
        if not stamp > last:
            summary.out_of_order += 1
            return
        last = stamp
        pose = tracked.pose
        user_ned = pose_of.user_ned(pose) if pose_of is not None and pose.tracked else None
        publisher.put(encode_frame(stamp, pose.joints, summary.published, user_ned))
        summary.published += 1
        summary.tracked += int(pose.tracked)
        summary.hands += int(bool(np.isfinite(pose.joints[_HAND_ROWS]).all(axis=1).any()))
        times.append(frame.stamp)
        positions.append(pose.joints)
        overlay = None
        if writer is not None and frame.image is not None:
            overlay = draw_overlay(frame.image, pose, tracked.front, backend.name)
            writer.write(overlay)
        if viewer is not None and frame.image is not None and time.monotonic() >= next_view:
            next_view = time.monotonic() + 1.0 / settings.publish_view
            if overlay is None:
                overlay = draw_overlay(frame.image, pose, tracked.front, backend.name)
            try:
                viewer.put(encode_view(overlay))
                summary.views_published += 1
            except ValueError:  # a picture that cannot go out must not stop the joints
                pass
        if on_frame is not None:
            on_frame(tracked)

    frames = source.frames()
    if settings.max_frames is not None:
        frames = (f for f, _ in zip(frames, range(settings.max_frames), strict=False))
    started = time.perf_counter()
    try:
        FramePacer(handle, 0.0 if source.live else settings.speed).run(frames)
    except KeyboardInterrupt:
        pass
    finally:
        summary.seconds = time.perf_counter() - started
        source.close()
        backend.close()
        publisher.undeclare()
        if viewer is not None:
            viewer.undeclare()
        if writer is not None:
            writer.close()
            summary.view_frames = writer.frames
        summary.camera_dropped = int(getattr(source, "dropped", 0))
        summary.stage_s = stage_s
        drain(session, settings.user)
        if own_session:
            session.close()
    if settings.save is not None and times:
        summary.recording = _save(settings, times, positions, backend.name)
    return summary


def _describe(backend) -> str:
    model = getattr(backend, "model", None)
    return f"{backend.name} ({model})" if isinstance(model, str) else backend.name


def _joints_publisher(session, user: str, wait: float, say: Callable[[str], None] | None):
    """The joints publisher, after waiting (``wait`` s at most, said when it is more than a
    moment) for a subscriber: Zenoh drops what is put before one is known."""
    from contract import keys

    from .publish import declare_joints_publisher, wait_for_subscriber

    publisher = declare_joints_publisher(session, user, min(wait, 0.3))
    if wait > 0.3 and not publisher.matching_status.matching:
        if say is not None:
            say(
                f"waiting up to {wait:g} s for a subscriber (the service) on "
                f"{keys.joints(user)}; --wait 0 starts at once"
            )
        if not wait_for_subscriber(publisher, wait - 0.3) and say is not None:
            say("no subscriber yet: tracking anyway (frames nobody reads are lost)")
    return publisher


def _declare_view_publisher(session, settings: TrackSettings):
    """The publisher of annotated frames (``--publish-view``), or None. It drops a frame
    rather than wait on a congested link: the joints must never queue behind a picture."""
    if settings.publish_view <= 0:
        return None
    import zenoh

    from contract import keys

    return session.declare_publisher(
        keys.view(settings.user), congestion_control=zenoh.CongestionControl.DROP
    )


def _open_session(settings: TrackSettings, wait: float):
    """A Zenoh session (retrying ``wait`` seconds, as ``publish`` does); ConnectionError."""
    import zenoh

    from contract.session import make_config

    from .cli import _open

    connect = list(settings.connect) or None
    try:
        return _open(
            lambda: zenoh.open(
                make_config(settings.mode, connect=connect, credentials=settings.credentials)
            ),
            wait,
        )
    except zenoh.ZError as error:
        raise ConnectionError(f"no Zenoh session after {wait:g} s: {error}") from None


def _save(settings: TrackSettings, times, positions, backend: str) -> Path:
    assert settings.save is not None
    from contract.recording import save_recordings
    from recogniser.track import JointTrack

    source = settings.video or settings.images or f"camera {settings.camera}"
    track = JointTrack(
        np.asarray(times) - times[0],
        np.asarray(positions),
        JOINTS,
        subject=settings.user,
        source=str(source),
    )
    meta = {"tracker": f"pantomime track --backend {backend}", "source": str(source)}
    return save_recordings(settings.save, [track], meta)


# -- command line ------------------------------------------------------------------------------


def add_tracking_options(parser: argparse.ArgumentParser, user: str) -> None:
    """The options every command that runs the camera tracker takes (``track``, ``live``)."""
    from .camera.backends import AUTO, BACKENDS
    from .camera.blazepose import MODELS
    from .camera.pipeline import DEFAULT_FOV

    source = parser.add_mutually_exclusive_group()
    source.add_argument("--camera", type=int, metavar="N", help="OpenCV camera index (live)")
    source.add_argument("--video", metavar="FILE", help="a video file (replayed losslessly)")
    source.add_argument("--images", metavar="FOLDER", help="a folder of images, in name order")
    parser.add_argument(
        "--backend",
        default=AUTO,
        choices=(AUTO, *BACKENDS),
        help="auto: blazepose (MediaPipe, installed by make install) where it is installed, "
        "else thesis (the seed's method; needs `pantomime track train`)",
    )
    parser.add_argument(
        "--model", default="full", choices=MODELS, help="BlazePose's landmark model"
    )
    parser.add_argument(
        "--thesis-model",
        metavar="FILE",
        help="the thesis pose model file (default: the one `pantomime track train` wrote)",
    )
    parser.add_argument(
        "--min-face",
        type=float,
        metavar="PX",
        help="thesis backend: the smallest face (pixels) searched for (default 36; 12 "
        "searches the frame upscaled 2x, ~4x the cost while searching; a person farther "
        "than ~3 m is BlazePose's)",
    )
    parser.add_argument(
        "--fov",
        type=float,
        default=round(DEFAULT_FOV, 1),
        metavar="DEG",
        help="the camera's field of view across the image's longer side (square pixels)",
    )
    parser.add_argument("--focal", type=float, metavar="PX", help="focal length (overrides --fov)")
    parser.add_argument("--user", default=user, help="user id the person is tracked as")
    parser.add_argument("--view", metavar="FILE", help="write an annotated video (.mp4, .avi)")
    parser.add_argument(
        "--publish-view",
        type=float,
        default=0.0,
        metavar="HZ",
        help="put the annotated frame on pantomime/<user>/view (JPEG) for the operator's "
        "console, at most HZ a second (0: none)",
    )
    parser.add_argument(
        "--camera-pose",
        metavar="N,E,D,YAW,PITCH|FILE.toml",
        help="the camera in the field frame (NED m from the field origin, degrees): "
        "frames carry user_ned, so summons fly to the person",
    )


def tracking_settings(args: argparse.Namespace, **rest) -> TrackSettings:
    """:class:`TrackSettings` from the options of :func:`add_tracking_options` and the
    ``--speed`` and ``--frames`` every tracking command takes; ``rest`` are the command's own."""
    from .camera.camera_pose import CameraPose

    return TrackSettings(
        camera=args.camera,
        video=args.video,
        images=args.images,
        backend=args.backend,
        user=args.user,
        view=args.view,
        publish_view=args.publish_view,
        camera_pose=CameraPose.parse(args.camera_pose) if args.camera_pose else None,
        focal=args.focal,
        fov=args.fov,
        model=args.model,
        thesis_model=args.thesis_model,
        min_face=args.min_face,
        speed=args.speed,
        max_frames=args.frames,
        **rest,
    )


EXAMPLE = "pantomime track --video clip.mp4 --save out/session --view out/clip.mp4"


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "action", nargs="?", choices=["train"], help="train: build the thesis pose model"
    )
    parser.add_argument("train_args", nargs=argparse.REMAINDER, help=argparse.SUPPRESS)
    add_tracking_options(parser, user="alice")
    parser.add_argument("--connect", action="append", help="Zenoh endpoint, e.g. tcp/host:7447")
    parser.add_argument("--mode", default="peer", choices=("peer", "client"))
    parser.add_argument("--save", metavar="FOLDER", help="also write the joints as a recording")
    parser.add_argument(
        "--speed", type=float, default=1.0, help="replay speed-up; 0 = as fast as possible"
    )
    parser.add_argument("--fps", type=float, default=30.0, help="frame rate of --images")
    parser.add_argument("--frames", type=int, help="stop after this many frames")
    parser.add_argument(
        "--wait",
        type=float,
        metavar="S",
        help=f"seconds to reach --connect and a subscriber (default: {WAIT_S:g} for a camera "
        "or with --connect, else 0: a replay starts at once)",
    )
    from .cli import add_zenoh_arguments

    add_zenoh_arguments(parser)


def run(args: argparse.Namespace) -> int:
    if args.action == "train":
        return _train(args.train_args)
    if args.train_args:
        print(f"pantomime track: unexpected arguments {args.train_args}", file=sys.stderr)
        return 2
    from .camera.backends import BackendUnavailable
    from .cli import zenoh_credentials

    try:
        settings = tracking_settings(
            args,
            connect=tuple(args.connect or ()),
            mode=args.mode,
            save=args.save,
            images_fps=args.fps,
            wait=args.wait,
            credentials=zenoh_credentials(args),
        )
        summary = track(settings, on_frame=_progress(settings), say=_say)
    except (FileNotFoundError, ValueError, BackendUnavailable, OSError) as error:
        print(f"pantomime track: {error}", file=sys.stderr)
        return 2
    _report(settings, summary)
    return 0


def _say(line: str) -> None:
    print(line, flush=True)


def _progress(settings: TrackSettings) -> Callable:
    """Prints a line when tracking is gained or lost."""
    state = {"tracked": None}

    def on_frame(tracked) -> None:
        now = tracked.pose.tracked
        if now != state["tracked"]:
            what = "tracking" if now else f"tracking lost ({tracked.pose.state})"
            print(f"t={tracked.frame.stamp:8.2f}s {settings.user}: {what}", flush=True)
            state["tracked"] = now

    return on_frame


def _report(settings: TrackSettings, summary: TrackSummary) -> None:
    from contract import keys

    if summary.note:
        print(f"note: {summary.note}")
    share = summary.tracked / summary.frames if summary.frames else 0.0
    hands = summary.hands / summary.frames if summary.frames else 0.0
    stages = ", ".join(
        f"{k} {1000 * v / max(summary.frames, 1):.1f}" for k, v in summary.stage_s.items() if v
    )
    print(
        f"{summary.backend}: {summary.frames} frames in {summary.seconds:.1f} s "
        f"({summary.fps:.1f} fps), person tracked in {share:.0%}, a hand in {hands:.0%}; "
        f"{summary.published} published on {keys.joints(settings.user)}"
        f"; ms/frame: {stages}"
    )
    if summary.camera_dropped:
        print(f"{summary.camera_dropped} camera frames dropped (newer ones were tracked)")
    if summary.recording is not None:
        print(f"recording written to {summary.recording}")
    if settings.view:
        print(f"annotated video ({summary.view_frames} frames) written to {settings.view}")


def _train(argv: list[str]) -> int:
    """``pantomime track train ...``: the thesis pose model's trainer, when installed."""
    try:
        module = importlib.import_module(TRAIN_MODULE)
    except ModuleNotFoundError as error:
        print(f"pantomime track train: not available ({error})", file=sys.stderr)
        return 2
    from contract.command_line import present

    parser = argparse.ArgumentParser(
        prog="pantomime track train", description="build the thesis pose model"
    )
    module.configure(parser)
    present(parser, getattr(module, "EXAMPLE", None))
    return int(module.run(parser.parse_args(argv)) or 0)
