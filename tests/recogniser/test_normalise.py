"""The normalisations that make a person's circle and beckoning look like the robot's."""

import numpy as np
import pytest

from recogniser.normalise import level_plane, newest_stroke, newest_turns, winding
from recogniser.window_features import pace


def _circle(turns: float, normal=(0.0, 0.0, 1.0), n: int = 200) -> np.ndarray:
    normal = np.asarray(normal, float) / np.linalg.norm(normal)
    first = np.cross(normal, [0.3, 0.5, 0.7])
    first /= np.linalg.norm(first)
    second = np.cross(normal, first)
    angle = np.linspace(0.0, 2 * np.pi * turns, n, endpoint=False)
    return 0.2 * (np.cos(angle)[:, None] * first + np.sin(angle)[:, None] * second)


@pytest.mark.parametrize("normal", [(0, 0, 1), (1, 0, 0), (0.5, 0.5, 0.2), (0, 1, 0)])
def test_a_circle_in_any_plane_is_levelled(normal):
    level, spread = level_plane(_circle(1.0, normal))
    assert np.ptp(level[:, 1]) < 1e-9  # flat: no height left
    assert spread[0] < 1e-9 < spread[1]
    np.testing.assert_allclose(np.linalg.norm(level - level.mean(axis=0), axis=1), 0.2, atol=1e-9)


def test_a_level_path_is_left_as_it_is():
    path = _circle(1.0, (0, 1, 0))
    np.testing.assert_allclose(level_plane(path)[0], path, atol=1e-12)


@pytest.mark.parametrize("turns", [1.0, 1.5, 2.2])
def test_the_newest_turn_of_a_circle_is_one_turn(turns):
    level, _ = level_plane(_circle(turns))
    cut, made = newest_turns(level, 1.0)
    assert abs(made) == pytest.approx(turns, abs=0.02)
    angle = winding(cut)
    kept = turns if turns <= 1.1 else 1.0
    assert abs(angle[-1] - angle[0]) / (2 * np.pi) == pytest.approx(kept, abs=0.02)
    np.testing.assert_allclose(cut[-1], level[-1])  # it ends now


def test_the_newest_stroke_of_a_beckon_is_its_last_pull():
    t = np.arange(0.0, 1.51, 0.05)  # ends with a pull, at the near point
    depth = 0.15 * 0.5 * (1 - np.cos(2 * np.pi * t / 0.6))  # pull, return, pull...
    path = np.column_stack([0 * t, 0 * t, 0.4 - depth])
    stroke, reversals = newest_stroke(path, 0.05)
    assert reversals >= 2
    assert stroke[-1, 2] == pytest.approx(path[-1, 2])
    assert np.all(np.diff(stroke[:, 2]) <= 1e-9)  # only the pull: towards the body
    assert np.ptp(stroke[:, 2]) == pytest.approx(0.15, abs=0.02)
    one_pull = np.column_stack([0 * t, 0 * t, 0.4 - 0.2 * t / t[-1]])
    assert newest_stroke(one_pull, 0.05) == (pytest.approx(one_pull), 0)


def test_a_wave_reverses_twice_a_period_and_is_measured_at_its_real_speed():
    t = np.arange(0.0, 2.0, 0.05)
    wave = np.column_stack([0.08 * np.sin(2 * np.pi * 2.5 * t), 0 * t, 0 * t])
    motion = pace(wave)
    assert motion.reversals == pytest.approx(5.0, abs=0.6)
    # 2 pi f A = 1.26 m/s; displacement over 0.2 s (half a period) would read about 0.
    assert motion.peak_speed > 0.9
    assert motion.high_frequency > 0.5
