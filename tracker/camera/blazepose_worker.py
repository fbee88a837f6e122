"""BlazePose in its own environment: frames on stdin, landmarks on stdout.

Run by :class:`tracker.camera.blazepose.BlazePoseBackend` with the interpreter of
``.venv-blazepose`` (``make blazepose``): MediaPipe 0.10.21 needs numpy<2 and brings
opencv-contrib 4.11, so it cannot share the core's environment. This file imports only the
standard library, numpy and mediapipe (never pantomime), so that environment needs nothing
else. ``python blazepose_worker.py [--model lite|full|heavy] [--check]``: ``--check`` loads the
model once and exits 0; a model MediaPipe cannot load (lite and heavy are not in the wheel:
MediaPipe downloads them on first use, which fails offline) exits 3 with one line saying so.

Protocol (little-endian, one request then one answer, in order):

* the worker starts by writing ``b"PRDY"`` once MediaPipe has loaded;
* request ``b"PFRM" + uint32 height, width, channels`` then ``height*width*3`` bytes of a
  BGR image; answer ``b"PLMK" + uint32 n + float64 s`` (``s``: CPU seconds this process,
  all its threads, spent on the frame) then, when ``n == 33``, 33 x 4 float32 image
  landmarks (x, y normalised to the image, z, visibility) and 33 x 4 float32 world
  landmarks (x, y, z metres, hip-centred, y down, z away from the camera; visibility);
  ``n == 0``: nobody found;
* request ``b"PRST" + 12 zero bytes``: forget the tracked person (answer ``b"PRST"``).

Model: MediaPipe Pose (BlazePose GHUM 3D), ``--model`` lite, full (default; the only one
bundled in the 0.10.21 wheel) or heavy (``model_complexity`` 0, 1, 2), video mode (the
detector runs only when tracking is lost).
"""

from __future__ import annotations

import struct
import sys
import time

HEADER = struct.Struct("<4sIII")
ANSWER = struct.Struct("<4sId")
N_LANDMARKS = 33
MODELS = {"lite": 0, "full": 1, "heavy": 2}


def _read_exactly(stream, size: int) -> bytes:
    chunks, remaining = [], size
    while remaining:
        chunk = stream.read(remaining)
        if not chunk:
            break
        chunks.append(chunk)
        remaining -= len(chunk)
    return b"".join(chunks)


def _make_pose(model: str = "full"):
    import mediapipe as mp

    return mp.solutions.pose.Pose(
        static_image_mode=False,
        model_complexity=MODELS[model],
        smooth_landmarks=True,
        enable_segmentation=False,
        min_detection_confidence=0.5,
        min_tracking_confidence=0.5,
    )


def serve(source, sink, model: str = "full", pose=None) -> None:
    import numpy as np

    pose = pose if pose is not None else _make_pose(model)
    sink.write(b"PRDY")
    sink.flush()
    while True:
        header = _read_exactly(source, HEADER.size)
        if len(header) < HEADER.size:
            return  # the tracker closed the pipe: done
        magic, height, width, channels = HEADER.unpack(header)
        if magic == b"PRST":
            pose.close()
            pose = _make_pose(model)
            sink.write(b"PRST")
            sink.flush()
            continue
        if magic != b"PFRM" or channels != 3:
            raise SystemExit(f"blazepose worker: bad request {magic!r} ({channels} channels)")
        data = _read_exactly(source, height * width * channels)
        if len(data) < height * width * channels:
            return
        started = time.process_time()
        bgr = np.frombuffer(data, np.uint8).reshape(height, width, channels)
        result = pose.process(np.ascontiguousarray(bgr[:, :, ::-1]))
        if result.pose_landmarks is None or result.pose_world_landmarks is None:
            sink.write(ANSWER.pack(b"PLMK", 0, time.process_time() - started))
        else:
            image = [(p.x, p.y, p.z, p.visibility) for p in result.pose_landmarks.landmark]
            world = [(p.x, p.y, p.z, p.visibility) for p in result.pose_world_landmarks.landmark]
            sink.write(ANSWER.pack(b"PLMK", N_LANDMARKS, time.process_time() - started))
            sink.write(np.asarray(image, "<f4").tobytes() + np.asarray(world, "<f4").tobytes())
        sink.flush()


def _load(model: str):
    """The model, or exit 3 saying why not (one line on stderr)."""
    try:
        return _make_pose(model)
    except OSError as error:  # MediaPipe's download of a model not in the wheel failed
        print(
            f"blazepose worker: the {model} model is not installed and could not be "
            f"downloaded ({type(error).__name__}: {error})",
            file=sys.stderr,
        )
        raise SystemExit(3) from None


def main(argv: list[str]) -> int:
    args = argv[1:]
    model = "full"
    if "--model" in args:
        at = args.index("--model")
        model = args[at + 1] if at + 1 < len(args) else ""
        del args[at : at + 2]
    if model not in MODELS or args not in ([], ["--check"]):
        print(f"usage: blazepose_worker.py [--model {'|'.join(MODELS)}] [--check]", file=sys.stderr)
        return 2
    sink = sys.stdout.buffer
    if args != ["--check"]:
        sys.stdout = sys.stderr  # stdout is the protocol: MediaPipe's own prints go to the log
    pose = _load(model)
    if args == ["--check"]:
        pose.close()
        print(f"mediapipe pose ({model}) loads")
        return 0
    serve(sys.stdin.buffer, sink, model, pose)
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv))
