"""`pantomime eval` through the real CLI entry, on real recording folders in tmp."""

from __future__ import annotations

import json

import numpy as np
import pytest

from cli.main import main
from contract.recording import save_recordings
from recogniser.track import JointTrack
from tracker.scripted_mime import scripted_session

BEHAVIOURS = ("take_off", "land", "hover", "summon", "circle")


def cut_gestures(subject: str, seed: int, label_map=None) -> list[JointTrack]:
    """One scripted session per subject, cut into its labelled strokes (0.4 s margins)."""
    session, segments = scripted_session(BEHAVIOURS * 2, random_state=seed)
    gestures = []
    for segment in segments:
        piece = session.between(segment.start - 0.4, segment.end + 0.4)
        label = (label_map or {}).get(segment.behaviour, segment.behaviour)
        gestures.append(
            JointTrack(piece.times, piece.positions, piece.joint_names, label, subject, "scripted")
        )
    return gestures


@pytest.fixture(scope="module")
def gestures() -> list[JointTrack]:
    return [g for i, s in enumerate(("p1", "p2", "p3")) for g in cut_gestures(s, i)]


@pytest.fixture(scope="module")
def folder(tmp_path_factory, gestures):
    return save_recordings(tmp_path_factory.mktemp("data") / "mimes", gestures)


def run_eval(capsys, *args):
    code = main(["eval", *map(str, args), "--no-progress"])
    out, err = capsys.readouterr()
    return code, out, err


def test_kfold_prints_table_and_writes_report_and_png(capsys, folder, tmp_path):
    out_dir = tmp_path / "out"
    code, out, err = run_eval(
        capsys, folder, "--protocol", "kfold", "--folds", "3", "--repeats", "2", "--out", out_dir
    )
    assert code == 0, err
    assert "accuracy" in out and "balanced accuracy" in out and "recall %" in out
    assert "true \\ predicted" in out
    report = json.loads((out_dir / "report.json").read_text())
    assert report["protocol"] == "kfold"
    assert report["arguments"]["folds"] == 3 and report["arguments"]["repeats"] == 2
    assert report["recogniser"]["n_neighbors"] == 9
    result = report["result"]
    assert result["n_splits"] == 6 and len(result["folds"]) == 6
    assert np.sum(result["confusion"]) == 2 * 30  # each of 30 gestures tested once per repeat
    assert set(result["recall"]) == set(BEHAVIOURS)
    assert 0.0 <= result["accuracy_mean"] <= 1.0
    assert report["command"].startswith("pantomime eval")
    png = out_dir / "confusion.png"
    assert png.stat().st_size > 1000 and png.read_bytes()[:4] == b"\x89PNG"


def test_same_seed_same_numbers(capsys, folder, tmp_path):
    results = []
    for name in ("a", "b"):
        code, _, err = run_eval(
            capsys,
            folder,
            "--folds",
            "3",
            "--repeats",
            "2",
            "--seed",
            "7",
            "--out",
            tmp_path / name,
        )
        assert code == 0, err
        results.append(json.loads((tmp_path / name / "report.json").read_text())["result"])
    assert [f["accuracy"] for f in results[0]["folds"]] == [
        f["accuracy"] for f in results[1]["folds"]
    ]
    assert results[0]["confusion"] == results[1]["confusion"]


def test_loso_and_robot_to_human(capsys, folder, tmp_path):
    code, _, err = run_eval(capsys, folder, "--protocol", "loso", "--out", tmp_path / "l")
    assert code == 0, err
    assert json.loads((tmp_path / "l" / "report.json").read_text())["result"]["n_splits"] == 3
    code, _out, err = run_eval(
        capsys, folder, "--protocol", "robot-to-human", "--quick", "--out", tmp_path / "r"
    )
    assert code == 0, err
    report = json.loads((tmp_path / "r" / "report.json").read_text())
    assert report["library"]["flights"] == 5 * 30
    assert np.sum(report["result"]["confusion"]) == 30


def test_holdout_with_given_test_set(capsys, gestures, tmp_path):
    train = save_recordings(tmp_path / "train", [g for g in gestures if g.subject != "p3"])
    test = save_recordings(tmp_path / "test", [g for g in gestures if g.subject == "p3"])
    code, _out, err = run_eval(
        capsys, train, "--protocol", "holdout", "--test", test, "--out", tmp_path / "o"
    )
    assert code == 0, err
    assert (
        np.sum(json.loads((tmp_path / "o" / "report.json").read_text())["result"]["confusion"])
        == 10
    )


def assert_clean_error(code, err, *fragments):
    assert code == 2
    assert err.startswith("pantomime eval: ")
    assert "Traceback" not in err
    for fragment in fragments:
        assert fragment in err


def test_error_one_class(capsys, gestures, tmp_path):
    only = save_recordings(tmp_path / "one", [g for g in gestures if g.label == "hover"])
    code, _, err = run_eval(capsys, only, "--out", tmp_path / "o")
    assert_clean_error(code, err, "1 class", "'hover'", "at least two")


def test_error_too_few_samples_for_folds(capsys, folder, tmp_path):
    code, _, err = run_eval(capsys, folder, "--folds", "10", "--out", tmp_path / "o")
    assert_clean_error(code, err, "too few samples for 10 folds", "use fewer folds")


def test_error_unknown_labels_in_test_set(capsys, gestures, tmp_path):
    train = save_recordings(tmp_path / "train", [g for g in gestures if g.label != "circle"])
    test = save_recordings(tmp_path / "test", gestures[:10])
    code, _, err = run_eval(capsys, train, "--protocol", "holdout", "--test", test)
    assert_clean_error(code, err, "unknown labels in the test set", "circle")


def test_error_labels_not_in_behaviour_library(capsys, tmp_path):
    waves = cut_gestures("p1", 0, {"hover": "wave"})
    folder = save_recordings(tmp_path / "waves", waves)
    code, _, err = run_eval(capsys, folder, "--protocol", "robot-to-human", "--quick")
    assert_clean_error(code, err, "not among the library's behaviours", "wave")


def test_error_recordings_too_short(capsys, gestures, tmp_path):
    short = [
        g.between(g.times[0], g.times[0] + 0.5) if i % 7 == 0 else g for i, g in enumerate(gestures)
    ]
    folder = save_recordings(tmp_path / "short", short)
    code, _, err = run_eval(capsys, folder, "--folds", "3", "--repeats", "1")
    assert_clean_error(code, err, "too short for the window", "--skip-short")
    code, _out, err = run_eval(
        capsys, folder, "--folds", "3", "--repeats", "1", "--skip-short", "--out", tmp_path / "o"
    )
    assert code == 0 and "skipped" in err


def test_error_missing_path(capsys, tmp_path):
    code, _, err = run_eval(capsys, tmp_path / "nowhere")
    assert_clean_error(code, err, "does not exist")


def test_natops_slice_holdout(capsys, shared_data, tmp_path):
    from tracker.importers import load_natops

    natops = shared_data / "NATOPS_UEA"
    train = load_natops(natops / "NATOPS_TRAIN.ts")[::6]  # 30 of 180, all six signals
    test = load_natops(natops / "NATOPS_TEST.ts")[::6]
    train_folder = save_recordings(tmp_path / "train", train)
    test_folder = save_recordings(tmp_path / "test", test)
    code, _out, err = run_eval(
        capsys,
        train_folder,
        "--protocol",
        "holdout",
        "--test",
        test_folder,
        "--out",
        tmp_path / "o",
    )
    assert code == 0, err
    report = json.loads((tmp_path / "o" / "report.json").read_text())
    assert len(report["result"]["labels"]) == 6
    assert report["result"]["accuracy_mean"] > 1 / 6  # better than chance even on one hand
