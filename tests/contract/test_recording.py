"""The recording folder format: exact round trips, and every bad file named precisely."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from contract.recording import (
    MANIFEST,
    iter_recordings,
    load_manifest,
    load_recording,
    load_recordings,
    save_recordings,
)
from recogniser.joints import JOINTS, VEHICLE
from recogniser.track import JointTrack, RecordingError


def make_track(rng: np.random.Generator, n_frames: int = 6, **meta) -> JointTrack:
    times = np.cumsum(rng.uniform(0.01, 0.05, n_frames)) + 1 / 3
    positions = rng.normal(size=(n_frames, len(JOINTS), 3))
    # Numbers whose decimal forms are awkward: they must still come back bit for bit.
    positions[0, 0] = [0.1, -0.0, 1e-300]
    positions[1, 1] = [1 / 3, 2.0**60, -5e-324]
    positions[2, 3] = np.nan  # one joint lost for a frame
    positions[4] = np.nan  # the whole skeleton lost for a frame
    return JointTrack(times, positions, JOINTS, **meta)


@pytest.fixture
def tracks() -> list[JointTrack]:
    rng = np.random.default_rng(7)
    vehicle = JointTrack([0.0, 0.5, 1.0], rng.normal(size=(3, 1, 3)), (VEHICLE,), label="hover")
    return [
        make_track(rng, label="wave", subject="p06", source="MSRC12/P1_1_4_p06.csv.xz"),
        make_track(rng, n_frames=5, label="Spread wings / ünïcode", subject=None, source=None),
        vehicle,
    ]


@pytest.fixture
def folder(tmp_path: Path, tracks: list[JointTrack]) -> Path:
    return save_recordings(tmp_path / "session", tracks, meta={"operator": "ab", "take": 3})


def first_csv(folder: Path) -> Path:
    return folder / load_manifest(folder)["recordings"][0]["file"]


# --- round trips -------------------------------------------------------------------------


def test_save_then_load_gives_back_exactly_the_same_tracks(folder, tracks):
    loaded = load_recordings(folder)

    assert len(loaded) == len(tracks)
    for original, back in zip(tracks, loaded, strict=True):
        assert back.equals(original)  # times, positions incl. NaN pattern, names, metadata
        assert np.array_equal(np.isnan(back.positions), np.isnan(original.positions))


def test_manifest_is_human_readable_and_keeps_the_folder_meta(folder, tracks):
    manifest = load_manifest(folder)

    assert manifest["format"] == "pantomime-recordings"
    assert manifest["version"] == 1
    assert manifest["meta"] == {"operator": "ab", "take": 3}
    entry = manifest["recordings"][0]
    assert entry == {
        "file": "0000_wave.csv",
        "label": "wave",
        "subject": "p06",
        "source": "MSRC12/P1_1_4_p06.csv.xz",
        "joint_names": list(JOINTS),
        "n_frames": 6,
    }
    assert "\n  " in (folder / MANIFEST).read_text()  # indented, not one long line


def test_csv_has_the_documented_header_and_empty_fields_for_untracked_joints(folder):
    lines = first_csv(folder).read_text().splitlines()

    assert lines[0].split(",")[:4] == ["time", "head_x", "head_y", "head_z"]
    assert len(lines) == 1 + 6
    frame_4 = lines[1 + 4].split(",")
    assert frame_4[1:] == [""] * (3 * len(JOINTS))
    assert "nan" not in first_csv(folder).read_text().lower()


def test_iter_recordings_yields_tracks_in_manifest_order(folder, tracks):
    labels = [track.label for track in iter_recordings(folder)]

    assert labels == [track.label for track in tracks]


def test_load_recording_of_a_listed_csv_uses_the_manifest_metadata(folder, tracks):
    assert load_recording(first_csv(folder)).equals(tracks[0])


def test_a_lone_csv_loads_with_its_path_as_source(folder, tmp_path, tracks):
    lone = tmp_path / "lone.csv"
    lone.write_text(first_csv(folder).read_text())

    track = load_recording(lone)

    assert (track.label, track.subject, track.source) == (None, None, str(lone))
    assert np.array_equal(track.positions, tracks[0].positions, equal_nan=True)


def test_load_recording_of_a_folder_needs_exactly_one_recording(tmp_path, folder, tracks):
    single = save_recordings(tmp_path / "single", tracks[:1])
    assert load_recording(single).equals(tracks[0])

    with pytest.raises(RecordingError, match="holds 3 recordings"):
        load_recording(folder)


def test_an_existing_recording_folder_is_kept_unless_overwrite(folder, tracks):
    with pytest.raises(FileExistsError, match="overwrite=True"):
        save_recordings(folder, tracks[:1])

    save_recordings(folder, tracks[1:2], overwrite=True)

    assert [t.label for t in load_recordings(folder)] == [tracks[1].label]
    assert sorted(p.name for p in folder.iterdir()) == ["0000_spread_wings_n_code.csv", MANIFEST]


def test_a_folder_that_is_not_a_recording_folder_is_never_written_into(tmp_path, tracks):
    other = tmp_path / "photos"
    other.mkdir()
    (other / "cat.jpg").write_bytes(b"...")

    with pytest.raises(FileExistsError, match="not a recording folder"):
        save_recordings(other, tracks, overwrite=True)
    assert [p.name for p in other.iterdir()] == ["cat.jpg"]


def test_an_empty_existing_folder_is_fine(tmp_path, tracks):
    (tmp_path / "empty").mkdir()

    save_recordings(tmp_path / "empty", tracks)

    assert len(load_recordings(tmp_path / "empty")) == 3


def test_meta_that_is_not_json_fails_before_anything_is_written(tmp_path, tracks):
    with pytest.raises(TypeError):
        save_recordings(tmp_path / "new", tracks, meta={"when": object()})
    assert not (tmp_path / "new").exists()


# --- bad files ---------------------------------------------------------------------------


def replace_line(path: Path, line: int, edit) -> None:
    """Rewrite one line of a text file with ``edit(line, previous_line)``."""
    lines = path.read_text().splitlines()
    lines[line] = edit(lines[line], lines[line - 1] if line else "")
    path.write_text("\n".join(lines) + "\n")


def set_cell(column: int, value: str):
    """An edit of one cell; ``"repeat"`` copies the previous row's cell (a repeated time)."""

    def edit(line: str, previous: str) -> str:
        cells = line.split(",")
        cells[column] = previous.split(",")[column] if value == "repeat" else value
        return ",".join(cells)

    return edit


@pytest.mark.parametrize(
    ("frame", "edit", "problem"),
    [
        (1, lambda line, _: line + ",0.5", "fields, expected"),
        (2, lambda line, _: line.rsplit(",", 1)[0], "fields, expected"),
        (2, set_cell(3, "12,5"), "fields, expected"),
        (3, set_cell(2, "abc"), "head_y is 'abc', not a number"),
        (0, set_cell(1, "nan"), "never nan or inf"),
        (5, set_cell(6, "inf"), "never nan or inf"),
        (5, set_cell(0, "-inf"), "never nan or inf"),
        (0, set_cell(0, ""), "time is '', not a number"),
        (2, set_cell(0, "0.0"), "timestamps must increase"),  # goes backwards
        (3, set_cell(0, "repeat"), "timestamps must increase"),
        (1, set_cell(2, ""), "some but not all coordinates missing"),
    ],
)
def test_a_bad_row_names_the_file_and_the_frame(folder, frame, edit, problem):
    csv_path = first_csv(folder)
    replace_line(csv_path, 1 + frame, edit)

    with pytest.raises(RecordingError) as caught:
        load_recordings(folder)

    assert caught.value.frame == frame
    assert str(csv_path) in str(caught.value)
    assert f"frame {frame}" in str(caught.value)
    assert problem in str(caught.value)


def edit_manifest(folder: Path, change) -> Path:
    path = folder / MANIFEST
    manifest = json.loads(path.read_text())
    change(manifest)
    path.write_text(json.dumps(manifest))
    return path


def set_entry(key, value):
    return lambda manifest: manifest["recordings"][0].__setitem__(key, value)


@pytest.mark.parametrize(
    ("damage", "blamed", "problem"),
    [
        (lambda f: (f / MANIFEST).unlink(), "folder", "no manifest.json"),
        (lambda f: (f / MANIFEST).write_text('{"format": '), "manifest", "not valid JSON"),
        (lambda f: edit_manifest(f, lambda m: m.update(format="x")), "manifest", "format"),
        (lambda f: edit_manifest(f, lambda m: m.update(version=9)), "manifest", "version 9"),
        (lambda f: first_csv(f).unlink(), "csv", "does not exist"),
        (lambda f: first_csv(f).write_text(""), "csv", "empty"),
        (
            lambda f: replace_line(first_csv(f), 0, lambda h, _: h.replace("head_", "nose_")),
            "csv",
            "unknown joint 'nose'",
        ),
        (
            lambda f: replace_line(first_csv(f), 0, lambda h, _: h.replace("head_y", "head_q")),
            "csv",
            "expected ['head_x', 'head_y', 'head_z']",
        ),
        (
            lambda f: first_csv(f).write_text(first_csv(f).read_text().splitlines()[0] + "\n"),
            "csv",
            "no frames",
        ),
        (lambda f: edit_manifest(f, set_entry("n_frames", 7)), "csv", "manifest says 7"),
        (lambda f: edit_manifest(f, set_entry("file", "../x.csv")), "manifest", "file name"),
        (lambda f: edit_manifest(f, set_entry("label", 3)), "manifest", "label must be"),
        (
            lambda f: edit_manifest(f, set_entry("joint_names", ["head"])),
            "csv",
            "differ from the manifest",
        ),
    ],
)
def test_a_bad_folder_names_the_file_and_the_problem(folder, damage, blamed, problem):
    blamed_path = {"folder": folder, "manifest": folder / MANIFEST, "csv": first_csv(folder)}
    damage(folder)

    with pytest.raises(RecordingError) as caught:
        load_recordings(folder)

    assert str(caught.value).startswith(f"{blamed_path[blamed]}: ")
    assert problem in str(caught.value)


def test_float_text_is_shortest_round_trip():
    # The promise the format rests on: repr() of a float reads back as the same float.
    for value in [0.1, 1 / 3, 2.0**-1074, 1.7976931348623157e308, -0.0]:
        assert float(repr(value)) == value
        assert math.copysign(1, float(repr(value))) == math.copysign(1, value)
