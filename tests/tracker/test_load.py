"""load_any: recordings and dataset files recognised by their structure."""

from __future__ import annotations

import numpy as np
import pytest

from contract.recording import load_manifest, save_recordings
from recogniser.joints import JOINTS, VEHICLE
from recogniser.track import JointTrack, RecordingError
from tracker.load import load_any


@pytest.fixture
def tracks() -> list[JointTrack]:
    rng = np.random.default_rng(7)
    person = JointTrack([0.0, 0.1, 0.2], rng.normal(size=(3, len(JOINTS), 3)), JOINTS, label="wave")
    vehicle = JointTrack([0.0, 0.5, 1.0], rng.normal(size=(3, 1, 3)), (VEHICLE,), label="hover")
    return [person, vehicle]


def test_load_any_reads_recording_folders_and_csvs(tmp_path, tracks):
    folder = save_recordings(tmp_path / "session", tracks)
    assert [t.label for t in load_any(folder)] == ["wave", "hover"]
    first = folder / load_manifest(folder)["recordings"][0]["file"]
    assert load_any(first)[0].equals(tracks[0])


def test_load_any_names_a_file_it_cannot_read(tmp_path):
    odd = tmp_path / "notes.md"
    odd.write_text("hello")

    with pytest.raises(RecordingError, match=r"notes\.md: is not a format"):
        load_any(odd)
