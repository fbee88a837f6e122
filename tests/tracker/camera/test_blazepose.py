"""The BlazePose backend for real: MediaPipe in its own environment (``make blazepose``).

Skipped, saying why, when that environment is absent; the mapping and the 3D fit are
tested without it in ``test_geometry.py``.
"""

from __future__ import annotations

import numpy as np
import pytest

from recogniser.joints import JOINTS
from tracker.body import canonical_to_camera
from tracker.camera.blazepose import BlazePoseBackend, BlazePoseUnavailable, find_python
from tracker.camera.evaluation import compare_2d
from tracker.camera.pipeline import track_frames
from tracker.camera.sources import Frame

try:
    PYTHON = find_python()
except BlazePoseUnavailable as error:
    pytest.skip(f"BlazePose environment absent ({error})", allow_module_level=True)


@pytest.fixture(scope="module")
def backend():
    with BlazePoseBackend(PYTHON) as blazepose:
        yield blazepose


def test_blazepose_follows_the_annotated_goalkeeper(jhmdb, backend) -> None:
    """JHMDB's human-annotated joints: BlazePose is within ~20 px on this 320x240 clip
    (measured 17 px overall); every frame has a person."""
    _, frames, annotated = jhmdb
    backend.reset()
    tracked = list(track_frames((Frame(i / 30, f, i) for i, f in enumerate(frames)), backend))
    assert all(t.pose.tracked for t in tracked)
    scores = compare_2d(np.array([t.pose.pixels for t in tracked]), annotated)
    assert scores["all"]["mean_px"] < 25.0
    assert scores["shoulder_left"]["pck"] >= 0.4 and scores["shoulder_right"]["pck"] >= 0.4


def test_blazepose_places_a_webcam_signer_about_a_metre_away_and_loses_a_blank(
    asl_clip, backend
) -> None:
    _, frames = asl_clip("again")
    backend.reset()
    poses = [backend.process(f, i / 30)[0] for i, f in enumerate(frames[:10])]
    assert all(p.tracked for p in poses)
    head = canonical_to_camera(poses[-1].joints[JOINTS.index("head")])
    assert 0.6 < head[2] < 2.5  # metres ahead of the camera (the flat model says ~1.1)
    left, right = (
        poses[-1].pixels[JOINTS.index("shoulder_left")],
        poses[-1].pixels[JOINTS.index("shoulder_right")],
    )
    assert left[0] > right[0]  # the subject's left shoulder is on the image's right
    backend.reset()
    blank = backend.process(np.zeros((480, 640, 3), np.uint8), 1.0)[0]
    assert not blank.tracked and np.isnan(blank.joints).all()


def test_blazepose_frames_reach_the_service_over_zenoh(asl_clip) -> None:
    from contract.fitted import shipped_rejection
    from contract.session import make_config
    from recogniser.model import BehaviourModel
    from recogniser.pipeline import fit_library
    from recogniser.synthetic_flights import synthetic_behaviours
    from service.hub import StreamHub
    from service.testing import loopback_endpoint, poll_until
    from service.zenoh_bridge import ZenohBridge
    from tracker.track_cmd import TrackSettings, track

    pipeline, config = fit_library(synthetic_behaviours(20, random_state=0))
    hub = StreamHub(
        BehaviourModel.from_pipeline(pipeline).with_rejection(shipped_rejection()), config
    )
    path, _ = asl_clip("hungry")
    endpoint = loopback_endpoint()
    settings = TrackSettings(
        video=str(path), backend="blazepose", connect=(endpoint,), speed=0.0, max_frames=12
    )
    with ZenohBridge(hub, make_config(listen=[endpoint])):
        summary = track(settings)
        assert poll_until(lambda: hub.metrics.frames_in >= 12)
    assert summary.published == summary.tracked == hub.metrics.frames_in == 12
    assert hub.metrics.frames_dropped == 0 and hub.rejected_frames() == 0


def test_the_lite_model_loads_or_is_said_missing_with_the_command_that_fetches_it(
    asl_clip,
) -> None:
    """mediapipe 0.10.21 bundles only the full model; lite is downloaded on first use."""
    from tracker.camera.backends import BackendOptions, BackendUnavailable, make_backend

    try:
        choice = make_backend("blazepose", BackendOptions(blazepose_model="lite"))
    except BackendUnavailable as error:  # offline: MediaPipe could not download it
        assert "make blazepose-models" in str(error) and "--model full" in str(error)
        return
    _, frames = asl_clip("again")
    with choice.backend as lite:
        assert lite.model == "lite"
        assert lite.process(frames[5], 0.0)[0].tracked
