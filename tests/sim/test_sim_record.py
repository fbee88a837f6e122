"""``sim record``: the flown behaviour library, in the project's recording format."""

from __future__ import annotations

import argparse

import numpy as np
import pytest

from contract.recording import load_manifest, load_recordings
from sim import cli
from sim.record import BEHAVIOURS, record_behaviours


@pytest.fixture(scope="module")
def library():
    return record_behaviours(per_behaviour=4, seed=11)


def test_every_behaviour_is_flown_with_the_right_metadata(library):
    assert [t.label for t in library] == [b for b in BEHAVIOURS for _ in range(4)]
    for track in library:
        assert track.joint_names == ("vehicle",)
        assert track.source == "sim" and track.subject.startswith("sim-")
        assert track.times[0] == 0.0 and 2.5 < track.duration < 25.0
        assert track.frame_rate == pytest.approx(20.0, rel=0.05)
        assert not np.isnan(track.positions).any()
    assert len({t.subject for t in library}) == len(library)  # each flight its own vehicle


def by(library, label):
    return [t.joint("vehicle") for t in library if t.label == label]


def test_take_off_and_land_move_vertically_in_the_canonical_frame(library):
    for p in by(library, "take_off"):
        assert p[0, 1] == pytest.approx(0.0, abs=0.01)  # y is up: starts on the ground
        assert 0.9 < p[-1, 1] < 6.3
        assert np.ptp(p[:, [0, 2]], axis=0).max() < 0.8
    for p in by(library, "land"):
        assert 0.9 < p[0, 1] < 6.3 and p[-1, 1] == pytest.approx(0.0, abs=0.01)


def test_summon_stops_at_a_safe_distance_and_circle_stays_level(library):
    for p in by(library, "summon"):
        start, end = np.hypot(p[0, 0], p[0, 2]), np.hypot(p[-1, 0], p[-1, 2])
        assert start > 2.8 and 0.6 < end < 2.9  # towards the user at the origin
    for p in by(library, "circle"):
        assert np.ptp(p[:, 1]) < 0.8  # in the horizontal plane
        assert np.ptp(p[:, [0, 2]], axis=0).max() > 1.5
    for p in by(library, "hover"):
        assert np.ptp(p, axis=0).max() < 1.5


def test_recording_is_seeded():
    a = record_behaviours(1, seed=5, behaviours=("hover", "circle"))
    b = record_behaviours(1, seed=5, behaviours=("hover", "circle"))
    c = record_behaviours(1, seed=6, behaviours=("hover", "circle"))
    assert all(x.equals(y) for x, y in zip(a, b, strict=True))
    assert not a[0].equals(c[0])


def test_cli_record_writes_a_loadable_library(tmp_path):
    parser = argparse.ArgumentParser()
    cli.configure(parser)
    out = tmp_path / "flown"
    args = parser.parse_args(["record", "--out", str(out), "--per-behaviour", "2", "--seed", "3"])
    assert cli.run(args) == 0
    tracks = load_recordings(out)
    assert sorted({t.label for t in tracks}) == sorted(BEHAVIOURS)
    assert len(tracks) == 10
    assert load_manifest(out)["meta"]["seed"] == 3


def test_cli_run_flags_map_onto_settings():
    parser = argparse.ArgumentParser()
    cli.configure(parser)
    args = parser.parse_args(["--speed", "3", "run", "--vehicles", "2", "--wind", "1,-2"])
    assert (args.speed, args.vehicles, args.wind) == (3.0, 2, (1.0, -2.0))
    with pytest.raises(SystemExit):
        parser.parse_args(["run", "--wind", "north"])
