"""The BlazePose backend: MediaPipe Pose in a worker process, mapped to pantomime's joints.

MediaPipe 0.10.21 is the last wheel that bundles its pose models (later ones download them
at run time, which fails offline); it needs numpy<2. So it runs in an environment of its
own (``.venv-blazepose``, ``make blazepose``) as a worker process
(:mod:`tracker.camera.blazepose_worker`) fed raw frames through a pipe; the mapping and the
3D fit below are numpy and run here.

Joints from BlazePose's 33 landmarks (its left/right are the subject's, as ours):

=================  ==========================================================
head               midpoint of the ears (the head's centre, as a Kinect's head)
neck               midpoint of the shoulders (a Kinect's shoulder centre)
shoulder, elbow,   the landmarks of the same name
wrist
hand               mean of wrist, index and pinky knuckles (the palm's centre)
torso              62% of the way from the shoulders' to the hips' midpoint
                   (a Kinect's mid-spine: MSRC-12's neck-to-torso 0.34 m over a
                   ~0.55 m shoulders-to-hips span)
=================  ==========================================================

A joint is NaN when any landmark it needs has visibility below ``min_visibility``.

3D: BlazePose's world landmarks ``W_i`` are metres about the hips' centre, axes as the
camera's (x right, y down, z away). The camera-frame position is ``W_i + t``; ``t`` is
fitted so the projections ``K (W_i + t)`` land on the image landmarks ``(u_i, v_i)``.
Multiplying out the projection makes that linear in ``t``::

    f_x t_x - (u_i - c_x) t_z = (u_i - c_x) Z_i - f_x X_i
    f_y t_y - (v_i - c_y) t_z = (v_i - c_y) Z_i - f_y Y_i

solved by least squares over the landmarks, each row weighted by its visibility (an
algebraic error: with the body's depth small against its distance, close to the
reprojection error). Poses are then turned into the canonical frame
(:func:`~tracker.body.camera_to_canonical`).
"""

from __future__ import annotations

import os
import select
import struct
import subprocess
import tempfile
import time as _time
from pathlib import Path
from typing import NoReturn

import numpy as np

from recogniser.joints import JOINTS

from ..body import BodyPose, CameraIntrinsics, camera_to_canonical
from .pipeline import intrinsics_for

WORKER = Path(__file__).with_name("blazepose_worker.py")
MODELS = ("lite", "full", "heavy")  # BlazePose's landmark models; full is in the wheel
ENV_VAR = "PANTOMIME_BLAZEPOSE_PYTHON"
N_LANDMARKS = 33
_HEADER = struct.Struct("<4sIII")
_ANSWER = struct.Struct("<4sId")

# BlazePose landmark indices.
NOSE, LEFT_EAR, RIGHT_EAR = 0, 7, 8
SHOULDER = {"left": 11, "right": 12}
ELBOW = {"left": 13, "right": 14}
WRIST = {"left": 15, "right": 16}
PINKY = {"left": 17, "right": 18}
INDEX = {"left": 19, "right": 20}
HIP = {"left": 23, "right": 24}
TORSO_FRACTION = 0.62

# Each joint as (landmarks averaged, weights): a joint is the weighted mean of landmarks.
JOINT_LANDMARKS: dict[str, tuple[tuple[int, ...], tuple[float, ...]]] = {
    "head": ((LEFT_EAR, RIGHT_EAR), (0.5, 0.5)),
    "neck": ((SHOULDER["left"], SHOULDER["right"]), (0.5, 0.5)),
    "torso": (
        (SHOULDER["left"], SHOULDER["right"], HIP["left"], HIP["right"]),
        (
            (1 - TORSO_FRACTION) / 2,
            (1 - TORSO_FRACTION) / 2,
            TORSO_FRACTION / 2,
            TORSO_FRACTION / 2,
        ),
    ),
}
for _side in ("left", "right"):
    JOINT_LANDMARKS[f"shoulder_{_side}"] = ((SHOULDER[_side],), (1.0,))
    JOINT_LANDMARKS[f"elbow_{_side}"] = ((ELBOW[_side],), (1.0,))
    JOINT_LANDMARKS[f"wrist_{_side}"] = ((WRIST[_side],), (1.0,))
    JOINT_LANDMARKS[f"hand_{_side}"] = (
        (WRIST[_side], INDEX[_side], PINKY[_side]),
        (1 / 3, 1 / 3, 1 / 3),
    )
assert set(JOINT_LANDMARKS) == set(JOINTS)


class BlazePoseUnavailable(RuntimeError):
    """BlazePose's environment is missing or its worker failed; the message says what to do."""


def fit_translation(
    world: np.ndarray, pixels: np.ndarray, intrinsics: CameraIntrinsics, weights: np.ndarray
) -> np.ndarray:
    """The ``t`` placing world landmarks ``(N, 3)`` (camera axes) so they project on
    ``pixels`` ``(N, 2)``; linear least squares weighted by ``weights`` ``(N,)``."""
    k = intrinsics
    x, y, z = world[:, 0], world[:, 1], world[:, 2]
    du, dv = pixels[:, 0] - k.cx, pixels[:, 1] - k.cy
    n = len(world)
    a = np.zeros((2 * n, 3))
    b = np.zeros(2 * n)
    a[:n, 0], a[:n, 2], b[:n] = k.fx, -du, du * z - k.fx * x
    a[n:, 1], a[n:, 2], b[n:] = k.fy, -dv, dv * z - k.fy * y
    w = np.sqrt(np.concatenate([weights, weights]))
    solution, *_ = np.linalg.lstsq(a * w[:, None], b * w, rcond=None)
    return solution


def landmarks_to_pose(
    time: float,
    image_landmarks: np.ndarray,
    world_landmarks: np.ndarray,
    intrinsics: CameraIntrinsics,
    min_visibility: float = 0.5,
) -> BodyPose:
    """Pantomime's joints from BlazePose's ``(33, 4)`` image and world landmarks.

    ``image_landmarks`` are ``(x, y, z, visibility)`` with x, y normalised to the image,
    ``world_landmarks`` ``(x, y, z, visibility)`` in metres. Lost (all NaN) when fewer than
    six landmarks are visible enough to fit the translation or it puts the body behind the
    camera.
    """
    k = intrinsics
    image_landmarks = np.asarray(image_landmarks, float)
    world_landmarks = np.asarray(world_landmarks, float)
    pixels = image_landmarks[:, :2] * [k.width, k.height] - 0.5  # pixel centres
    visibility = image_landmarks[:, 3]
    visible = visibility >= min_visibility
    if visible.sum() < 6:
        return BodyPose.lost(time, "pose not visible")
    world = world_landmarks[:, :3]
    t = fit_translation(world[visible], pixels[visible], k, visibility[visible])
    camera = world + t
    if not np.isfinite(t).all() or (camera[visible, 2] <= 0.1).any():
        return BodyPose.lost(time, "pose fit failed")
    joints = np.full((len(JOINTS), 3), np.nan)
    joint_pixels = np.full((len(JOINTS), 2), np.nan)
    for j, name in enumerate(JOINTS):
        indices, weights = JOINT_LANDMARKS[name]
        if not visible[list(indices)].all():
            continue
        w = np.asarray(weights)[:, None]
        joints[j] = (camera[list(indices)] * w).sum(axis=0)
        joint_pixels[j] = (pixels[list(indices)] * w).sum(axis=0)
    return BodyPose(time, camera_to_canonical(joints), joint_pixels, True, "tracking")


def find_python() -> Path:
    """The interpreter of BlazePose's environment: ``$PANTOMIME_BLAZEPOSE_PYTHON``, else
    ``.venv-blazepose`` next to the package (once ``make blazepose`` has finished it);
    BlazePoseUnavailable otherwise."""
    explicit = os.environ.get(ENV_VAR)
    venv = Path(__file__).resolve().parents[2] / ".venv-blazepose"
    candidate = Path(explicit) if explicit else venv / "bin" / "python"
    finished = explicit or (venv / ".installed-stamp").is_file()
    if not candidate.is_file() or not finished:
        raise BlazePoseUnavailable(
            f"BlazePose needs its own environment and {candidate} does not exist: run "
            f"`make blazepose` in the repository (a venv with mediapipe==0.10.21), or set "
            f"{ENV_VAR} to a Python that has it"
        )
    return candidate


class BlazePoseBackend:
    """MediaPipe Pose through :mod:`~tracker.camera.blazepose_worker`, one frame at a time.

    Stage times: ``pose`` is the wall-clock round trip (sending the frame, the model,
    reading the landmarks); ``pose_worker_cpu`` the CPU seconds the worker reports spending
    on the frame (all its threads), for measuring on a shared machine.

    Parameters
    ----------
    python : path, optional
        The interpreter with mediapipe (default :func:`find_python`).
    model : {"lite", "full", "heavy"}
        BlazePose's landmark model (:data:`MODELS`): full is bundled with mediapipe
        0.10.21; lite and heavy are downloaded by MediaPipe on first use (network needed).
    focal, fov : float, optional
        Focal length in pixels or field of view in degrees
        (:func:`~tracker.camera.pipeline.intrinsics_for`).
    min_visibility : float
        Landmark visibility below which a joint is not reported.
    start_timeout : float
        Seconds the worker may take to load MediaPipe.
    """

    name = "blazepose"

    def __init__(
        self,
        python: str | Path | None = None,
        focal: float | None = None,
        min_visibility: float = 0.5,
        start_timeout: float = 60.0,
        model: str = "full",
        fov: float | None = None,
    ) -> None:
        if model not in MODELS:
            raise ValueError(f"no BlazePose model {model!r}; pick one of {', '.join(MODELS)}")
        self.python = Path(python) if python is not None else find_python()
        self.model = model
        self.focal, self.fov = focal, fov
        self.min_visibility = float(min_visibility)
        self.start_timeout = float(start_timeout)
        self._process: subprocess.Popen | None = None
        self._log: tempfile._TemporaryFileWrapper | None = None
        self.intrinsics: CameraIntrinsics | None = None

    def start(self) -> None:
        """Start the worker and wait until MediaPipe has loaded."""
        if self._process is not None:
            return
        self._log = tempfile.NamedTemporaryFile(prefix="blazepose-", suffix=".log")
        # -I: isolated, so the worker's folder (this package) is not on its import path.
        self._process = subprocess.Popen(
            [str(self.python), "-I", str(WORKER), "--model", self.model],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            stderr=self._log,
            env={**os.environ, "GLOG_minloglevel": "2", "TF_CPP_MIN_LOG_LEVEL": "2"},
        )
        assert self._process.stdout is not None
        waiting, _, _ = select.select([self._process.stdout], [], [], self.start_timeout)
        if not waiting:
            self._fail(f"did not load MediaPipe within {self.start_timeout:g} s")
        stdout = self._process.stdout
        if stdout.peek(1) == b"" and self._process.wait(timeout=10) == 3:  # type: ignore[attr-defined]
            self._fail_model()
        if self._read(4) != b"PRDY":
            self._fail("did not start")

    def _fail_model(self) -> NoReturn:
        self.close()
        raise BlazePoseUnavailable(
            f"BlazePose's {self.model} model is not installed: mediapipe 0.10.21 bundles only "
            f"the full model and downloads lite and heavy on first use, which needs the "
            f"network; run `make blazepose-models` once on a machine with network, or use "
            f"--model full"
        )

    def _read(self, size: int) -> bytes:
        assert self._process is not None and self._process.stdout is not None
        chunks, remaining = [], size
        while remaining:
            chunk = self._process.stdout.read(remaining)
            if not chunk:
                self._fail("stopped")
            chunks.append(chunk)
            remaining -= len(chunk)
        return b"".join(chunks)

    def _fail(self, what: str) -> NoReturn:
        detail = ""
        if self._log is not None:
            self._log.flush()
            detail = Path(self._log.name).read_text(errors="replace")[-1500:]
        self.close()
        raise BlazePoseUnavailable(f"the BlazePose worker ({self.python}) {what}:\n{detail}")

    def process(self, image: np.ndarray, time: float):
        if self._process is None:
            self.start()
        assert self._process is not None and self._process.stdin is not None
        started = _time.perf_counter()
        height, width = image.shape[:2]
        if self.intrinsics is None or (self.intrinsics.width, self.intrinsics.height) != (
            width,
            height,
        ):
            self.intrinsics = intrinsics_for(width, height, self.focal, self.fov)
        try:
            self._process.stdin.write(_HEADER.pack(b"PFRM", height, width, 3))
            self._process.stdin.write(np.ascontiguousarray(image, np.uint8).data)
            self._process.stdin.flush()
        except BrokenPipeError:
            self._fail("stopped")
        magic, n, worker_cpu = _ANSWER.unpack(self._read(_ANSWER.size))
        if magic != b"PLMK":
            self._fail(f"answered {magic!r}")
        if n == 0:
            pose = BodyPose.lost(time, "no person")
        else:
            raw = np.frombuffer(self._read(2 * n * 4 * 4), "<f4").reshape(2, n, 4)
            pose = landmarks_to_pose(time, raw[0], raw[1], self.intrinsics, self.min_visibility)
        timings = {"pose": _time.perf_counter() - started, "pose_worker_cpu": worker_cpu}
        return pose, None, timings

    def reset(self) -> None:
        """Forget the tracked person (after a gap in the frames)."""
        if self._process is None or self._process.stdin is None:
            return
        try:
            self._process.stdin.write(_HEADER.pack(b"PRST", 0, 0, 0))
            self._process.stdin.flush()
        except BrokenPipeError:
            self._fail("stopped")
        if self._read(4) != b"PRST":
            self._fail("did not reset")

    def close(self) -> None:
        process, self._process = self._process, None
        if process is not None:
            try:
                if process.stdin is not None:
                    process.stdin.close()
                process.wait(timeout=10)
            except (BrokenPipeError, subprocess.TimeoutExpired):
                process.kill()
                process.wait()
        if self._log is not None:
            self._log.close()
            self._log = None

    def __enter__(self) -> BlazePoseBackend:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
