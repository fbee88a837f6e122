"""Training writes one versioned file the tracker loads; a wrong or old file is refused clearly."""

import numpy as np
import pytest

from tracker.thesis import (
    ModelFileError,
    ThesisPoseEstimator,
    default_model_path,
    load_model,
    save_model,
)
from tracker.thesis.model import FORMAT, MODEL_FILENAME


def test_a_trained_model_round_trips_through_its_file(small_model, tmp_path):
    path = save_model(small_model, tmp_path / "pose")
    assert path.name == "pose.npz" and path.is_file()
    loaded = load_model(path)
    assert loaded.intrinsics == small_model.intrinsics
    for name in ("mean", "basis", "variances", "residual"):
        assert np.array_equal(getattr(loaded.subspace, name), getattr(small_model.subspace, name))
    for name in ("weights", "means", "covariances", "rates"):
        assert np.array_equal(getattr(loaded.motion, name), getattr(small_model.motion, name))
    assert loaded.motion.stay == small_model.motion.stay
    assert loaded.info["subjects"] == ["p01", "p02"]
    assert loaded.info["n_components"] in (2, 4)
    assert all(0.5 < g < 1 for g in loaded.motion.rates)
    assert ThesisPoseEstimator(loaded, particles=5, random_state=0) is not None


def test_training_records_what_it_did(small_model):
    info = small_model.info
    assert info["sequences"] == 4
    assert info["covered_poses"] < info["arm_poses"]  # Poisson disk thinned the poses
    assert set(info["bic"]) == {"2", "4"}
    assert 0.99 < info["explained_variance"] <= 1.0


def test_a_missing_file_says_how_to_build_one(tmp_path):
    with pytest.raises(ModelFileError, match="pantomime track train"):
        load_model(tmp_path / "nothing.npz")


def test_a_file_that_is_not_a_model_is_refused(tmp_path):
    text = tmp_path / "notes.npz"
    text.write_text("not a zip at all")
    with pytest.raises(ModelFileError, match="not a pose model file"):
        load_model(text)
    other = tmp_path / "other.npz"
    np.savez(other, weights=np.ones(3))
    with pytest.raises(ModelFileError, match="not a pantomime thesis pose model"):
        load_model(other)


def test_another_version_is_refused(small_model, tmp_path):
    path = save_model(small_model, tmp_path / "model.npz")
    with np.load(path) as data:
        arrays = {k: data[k] for k in data.files}
    arrays["version"] = np.array(0)
    np.savez(path, **arrays)
    with pytest.raises(ModelFileError, match=r"version 0.*reads version 1"):
        load_model(path)
    arrays["version"] = np.array(1)
    arrays["rates"] = arrays["rates"][:-1]
    np.savez(path, **arrays)
    with pytest.raises(ModelFileError, match="rates has shape"):
        load_model(path)
    assert str(arrays["format"]) == FORMAT


def test_the_default_path_follows_the_environment(monkeypatch, tmp_path):
    monkeypatch.setenv("PANTOMIME_CACHE", str(tmp_path / "cache"))
    assert default_model_path() == tmp_path / "cache" / MODEL_FILENAME
    monkeypatch.delenv("PANTOMIME_CACHE")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert default_model_path() == tmp_path / "xdg" / "pantomime" / MODEL_FILENAME


def test_make_estimator_loads_the_model_the_tracker_is_given(small_model, tmp_path):
    from tracker.body import CameraIntrinsics
    from tracker.thesis import make_estimator

    path = save_model(small_model, tmp_path / "model.npz")
    estimator = make_estimator(CameraIntrinsics().scaled(320, 240), str(path), particles=7)
    assert estimator.intrinsics.width == 320 and estimator.filters["left"].n_particles == 7
    with pytest.raises(ModelFileError, match="pantomime track train"):
        make_estimator(CameraIntrinsics(), str(tmp_path / "absent.npz"))
