"""Enrolment files: one a user, round trip, bad files and bad names refused."""

import json

import numpy as np
import pytest

from contract.enrolment import load_examples, load_folder, path_of, save_examples
from recogniser.enrolment import Examples


def _examples(n=3, length=32):
    rng = np.random.default_rng(0)
    return Examples(rng.normal(size=(n, length, 3)), ("hover", "summon", "hover")[:n])


def test_examples_round_trip_per_user(tmp_path):
    save_examples(tmp_path, "alice", _examples())
    save_examples(tmp_path, "bob", _examples(2))
    folder = load_folder(tmp_path)
    assert sorted(folder) == ["alice", "bob"]
    assert folder["alice"].behaviours == ("hover", "summon", "hover")
    np.testing.assert_allclose(folder["alice"].readings, _examples().readings, atol=1e-6)


def test_a_user_name_cannot_leave_the_folder(tmp_path):
    for bad in ("../evil", "a/b", "", "control"):
        with pytest.raises(ValueError):
            path_of(tmp_path, bad)


def test_bad_files_are_refused_naming_the_file(tmp_path):
    path = save_examples(tmp_path, "alice", _examples())
    content = json.loads(path.read_text())
    (tmp_path / "mallory.json").write_text(json.dumps(content))  # alice's takes as mallory's
    with pytest.raises(ValueError, match=r"mallory\.json.*alice"):
        load_examples(tmp_path / "mallory.json")
    content["examples"][0]["reading"] = [[0.0, 0.0]] * 32
    path.write_text(json.dumps(content))
    with pytest.raises(ValueError, match=r"alice\.json"):
        load_examples(path)
    path.write_text("[")
    with pytest.raises(ValueError, match="not an enrolment file"):
        load_examples(path)
    content["examples"][0]["reading"] = [[float("nan")] * 3] * 32
    path.write_text(json.dumps(content))
    with pytest.raises(ValueError, match="finite"):
        load_examples(path)
