import numpy as np
import pytest

from recogniser.resample import GapError, resample, resample_collection


def test_resampling_is_by_time_not_by_index():
    times = np.array([0.0, 0.1, 0.9, 1.0])  # uneven spacing
    points = times[:, None] * np.array([[1.0, 2.0, -1.0]])  # a straight line in time
    out = resample(times, points, 11)
    np.testing.assert_allclose(out, np.linspace(0, 1, 11)[:, None] * [1.0, 2.0, -1.0])


def test_short_gaps_are_bridged_and_long_gaps_refused():
    times = np.linspace(0, 1, 11)
    points = np.column_stack([times, times, times])
    points[4:6] = np.nan  # 0.3 s without tracking
    np.testing.assert_allclose(resample(times, points, 11, max_gap=0.35)[:, 0], times)
    with pytest.raises(GapError, match=r"gap of 0\.300 s"):
        resample(times, points, 11, max_gap=0.2)


def test_too_few_samples_is_an_error():
    with pytest.raises(GapError, match="at least 2"):
        resample(np.array([0.0, 1.0]), np.array([[0.0, 0, 0], [np.nan] * 3]), 8)


def test_span_outside_the_samples_holds_the_edge_values():
    out = resample(np.array([1.0, 2.0]), np.array([[1.0], [2.0]]), 3, start=0.0, end=2.0)
    np.testing.assert_allclose(out.ravel(), [1.0, 1.0, 2.0])


def test_collection_layout_is_cases_channels_timepoints():
    pairs = [(np.linspace(0, 1, n), np.ones((n, 3))) for n in (5, 9, 30)]
    assert resample_collection(pairs, 16).shape == (3, 3, 16)
