"""The behaviour library: seeded, varied, and extensible by data alone."""

import numpy as np

from contract.fitted import shipped_rejection
from recogniser.joints import JOINTS, VEHICLE
from recogniser.model import BehaviourModel
from recogniser.pipeline import RecogniserConfig, fit_library
from recogniser.streaming import run_stream
from recogniser.synthetic_flights import synthetic_behaviours
from recogniser.track import JointTrack
from recogniser.types import BEHAVIOURS
from tracker.scripted_mime import scripted_session


def test_same_seed_same_library_other_seed_other_library():
    a = synthetic_behaviours(3, random_state=11)
    b = synthetic_behaviours(3, random_state=11)
    c = synthetic_behaviours(3, random_state=12)
    assert all(x.equals(y) for x, y in zip(a, b, strict=True))
    assert not all(
        x.n_frames == y.n_frames and np.allclose(x.positions, y.positions)
        for x, y in zip(a, c, strict=True)
    )


def test_library_has_every_behaviour_with_varied_members():
    library = synthetic_behaviours(20, random_state=0)
    assert sorted({t.label for t in library}) == sorted(BEHAVIOURS)
    take_offs = [t for t in library if t.label == "take_off"]
    heights = [np.ptp(t.joint(VEHICLE)[:, 1]) for t in take_offs]
    durations = [t.duration for t in take_offs]
    assert max(heights) > 2 * min(heights)
    assert max(durations) > 1.5 * min(durations)


def _bob_flights(n, rng):
    """A new behaviour nobody coded: bobbing up and down about twice."""
    flights = []
    for _i in range(n):
        duration = rng.uniform(3, 8)
        t = np.arange(0, duration, 0.05)
        amplitude = rng.uniform(0.5, 2.0)
        cycles = rng.uniform(1.5, 2.5)
        y = 3 + amplitude * np.sin(2 * np.pi * cycles * t / duration + rng.uniform(0, 2 * np.pi))
        path = np.column_stack(
            [np.full_like(t, rng.uniform(-3, 3)), y, np.full_like(t, rng.uniform(-3, 3))]
        )
        path += rng.normal(0, 0.02, path.shape)
        flights.append(JointTrack(t, path[:, None], (VEHICLE,), label="bob", source="test"))
    return flights


def test_adding_a_behaviour_is_data_not_code():
    rng = np.random.default_rng(0)
    library = synthetic_behaviours(40, random_state=0) + _bob_flights(40, rng)
    # An oscillation needs more temporal modes than the seed's m = 2 to stand apart from a
    # hover whose drift is also small on average: a setting, not code.
    pipeline, config = fit_library(library, RecogniserConfig(n_modes=4))
    model = BehaviourModel.from_pipeline(pipeline).with_rejection(shipped_rejection())
    assert "bob" in model.classes
    # A person bobs their raised hand up and down twice: no human example was ever shown.
    track, _ = scripted_session(behaviours=("hover",), random_state=3)
    positions = np.array(track.positions)
    torso = positions[:, JOINTS.index("torso")]
    hand = JOINTS.index("hand_right")
    raised = (positions[:, hand, 1] - torso[:, 1]) > 0.1
    t = track.times[raised] - track.times[raised][0]
    positions[raised, hand, 1] += 0.12 * np.sin(2 * np.pi * t / 0.75)
    bobbing = JointTrack(track.times, positions, track.joint_names)
    decisions, _ = run_stream(bobbing, model, config)
    assert "bob" in {d.behaviour for d in decisions}
