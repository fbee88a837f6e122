"""BlazePose in its own environment: frames on stdin, landmarks on stdout.

Run by :class:`tracker.camera.blazepose.BlazePoseBackend` with the interpreter of
``.venv-blazepose`` (``make blazepose``): MediaPipe 0.10.21 needs numpy<2 and brings
opencv-contrib 4.11, so it cannot share the core's environment. This file imports only the
standard library, numpy and mediapipe (never pantomime), so that environment needs nothing
else. ``python blazepose_worker.py --check`` loads the model once and exits 0.

Protocol (little-endian, one request then one answer, in order):

* the worker starts by writing ``b"PRDY"`` once MediaPipe has loaded;
* request ``b"PFRM" + uint32 height, width, channels`` then ``height*width*3`` bytes of a
  BGR image; answer ``b"PLMK" + uint32 n + float64 s`` (``s``: CPU seconds this process,
  all its threads, spent on the frame) then, when ``n == 33``, 33 x 4 float32 image
  landmarks (x, y normalised to the image, z, visibility) and 33 x 4 float32 world
  landmarks (x, y, z metres, hip-centred, y down, z away from the camera; visibility);
  ``n == 0``: nobody found;
* request ``b"PRST" + 12 zero bytes``: forget the tracked person (answer ``b"PRST"``).

Model: MediaPipe Pose (BlazePose GHUM 3D), ``model_complexity=1`` (pose_landmark_full,
bundled in the 0.10.21 wheel), video mode (the detector runs only when tracking is lost).
"""

from __future__ import annotations

import struct
import sys
import time

HEADER = struct.Struct("<4sIII")
ANSWER = struct.Struct("<4sId")
N_LANDMARKS = 33


def _read_exactly(stream, size: int) -> bytes:
    chunks, remaining = [], size
    while remaining:
        chunk = stream.read(remaining)
        if not chunk:
            break
        chunks.append(chunk)
        remaining -= len(chunk)
    return b"".join(chunks)


def _make_pose():
    import mediapipe as mp

    return mp.solutions.pose.Pose(
        static_image_mode=False,
        model_complexity=1,
        smooth_landmarks=True,
        enable_segmentation=False,
        min_detection_confidence=0.5,
        min_tracking_confidence=0.5,
    )


def serve(source, sink) -> None:
    import numpy as np

    pose = _make_pose()
    sink.write(b"PRDY")
    sink.flush()
    while True:
        header = _read_exactly(source, HEADER.size)
        if len(header) < HEADER.size:
            return  # the tracker closed the pipe: done
        magic, height, width, channels = HEADER.unpack(header)
        if magic == b"PRST":
            pose.close()
            pose = _make_pose()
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


def main(argv: list[str]) -> int:
    if argv[1:] == ["--check"]:
        _make_pose().close()
        print("mediapipe pose loads")
        return 0
    serve(sys.stdin.buffer, sys.stdout.buffer)
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv))
