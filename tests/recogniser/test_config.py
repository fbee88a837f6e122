"""RecogniserConfig refuses settings that would crash or silently break the stream."""

import pytest

from recogniser.pipeline import RecogniserConfig


@pytest.mark.parametrize(
    ("bad", "named"),
    [
        ({"votes": 0}, "votes"),
        ({"enter_threshold": 0.3, "exit_threshold": 0.5}, "exit_threshold"),
        ({"enter_threshold": 1.5}, "enter_threshold"),
        ({"dwell": -0.1}, "dwell"),
        ({"dwell": float("nan")}, "dwell"),
        ({"behaviour_dwell": (("hover", -1.0),)}, "behaviour_dwell"),
        ({"hop": 0.0}, "hop"),
        ({"length": 1}, "length"),
        ({"n_modes": 0}, "n_modes"),
        ({"n_neighbors": 0}, "n_neighbors"),
        ({"min_coverage": 1.5}, "min_coverage"),
        ({"max_gap": -1.0}, "max_gap"),
        ({"origin": "middle"}, "origin"),
        ({"human_scale_floor": 0.0}, "human_scale_floor"),
        ({"candidates": ()}, "candidates"),
    ],
)
def test_a_bad_setting_is_refused_with_its_name(bad, named):
    with pytest.raises(ValueError, match=named):
        RecogniserConfig(**bad)


def test_the_defaults_are_valid_and_round_trip_through_a_dict():
    config = RecogniserConfig()
    assert RecogniserConfig(**config.as_dict()) == config
