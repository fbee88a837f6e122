"""The learnt rejection's file: the shipped one loads, matches its fit, and bad files are
refused with the command that refits them."""

import json

import numpy as np
import pytest

from contract.fitted import load_rejection, save_rejection, shipped_path, shipped_rejection
from recogniser.rejection import MimeRejection
from recogniser.types import BEHAVIOURS
from recogniser.window_features import FEATURES


def test_the_shipped_file_reproduces_its_probes_and_covers_the_five_behaviours():
    rejection = shipped_rejection()  # from_dict checks every probe
    assert set(rejection.behaviours) == set(BEHAVIOURS)
    parameters = json.loads(shipped_path().read_text())
    assert len(parameters["probes"]) >= 5
    assert parameters["features"] == list(FEATURES)


def test_the_shipped_file_matches_its_recorded_fit():
    """The summary the fitting command wrote agrees with the trees and threshold in force:
    the threshold is the chosen point's, that point kept within the limits it was chosen
    under, and every fit group had windows of its kind."""
    rejection = shipped_rejection()
    summary = rejection.summary
    assert rejection.command.startswith("python -m evaluation.fit_rejection")
    assert summary["chosen"]["threshold"] == rejection.threshold
    limits = summary["limits"]
    assert summary["chosen"]["real false motion per hour"] <= limits["motion_per_hour"] + 1e-9
    assert summary["chosen"]["real false hover per hour"] <= limits["hover_per_hour"] + 1e-9
    groups = summary["groups"]
    assert groups["fit flights"]["mime windows"] > 1000
    for negatives in ("fit everyday", "fit shapes", "real everyday"):
        assert groups[negatives]["other windows"] > 1000
        assert groups[negatives]["mime windows"] == 0


def test_a_file_round_trips_with_padded_splits(tmp_path):
    rng = np.random.default_rng(0)
    X = rng.normal(size=(400, len(FEATURES)))
    y = X[:, 3] > 0.2
    rejection = MimeRejection.fit(X, ["circle"] * 400, y, n_trees=30)
    assert np.isinf(rejection.trees["circle"].threshold).any()  # early leaves padded
    path = tmp_path / "rejection.json"
    save_rejection(rejection.with_threshold(0.7, "test"), path, X[:3], ["circle"] * 3)
    loaded = load_rejection(path)
    assert loaded.threshold == 0.7
    np.testing.assert_allclose(
        loaded.probabilities(X, "circle"), rejection.probabilities(X, "circle"), atol=1e-7
    )


def test_bad_files_are_refused_naming_the_file(tmp_path):
    broken = tmp_path / "broken.json"
    broken.write_text("{not json")
    with pytest.raises(ValueError, match=r"broken\.json.*refit"):
        load_rejection(broken)
    empty = tmp_path / "empty.json"
    empty.write_text("{}")
    with pytest.raises(ValueError, match=r"empty\.json"):
        load_rejection(empty)
    with pytest.raises(FileNotFoundError):
        load_rejection(tmp_path / "missing.json")
