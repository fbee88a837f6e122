"""Flight shapes: read from each behaviour's flights, never from its name."""

import numpy as np

from recogniser.flight_shape import FlightShape, LibraryShapes, shape_of
from recogniser.model import BehaviourModel
from recogniser.pipeline import RecogniserConfig, fit_library, prepare_flights
from recogniser.synthetic_flights import synthetic_behaviours
from recogniser.track import JointTrack


def test_the_synthetic_library_s_behaviours_have_the_shapes_their_flights_show(library):
    model = BehaviourModel.from_pipeline(fit_library(library, RecogniserConfig())[0])
    shapes = dict(zip(model.classes, model.shapes, strict=True))
    assert shapes == {
        "circle": FlightShape.PLANAR,
        "hover": FlightShape.STILL,
        "land": FlightShape.STROKE,
        "summon": FlightShape.STROKE,
        "take_off": FlightShape.STROKE,
    }
    assert model.shaped(FlightShape.PLANAR) == {model.classes.index("circle")}


def test_a_new_behaviour_named_anything_gets_the_shape_of_its_flights():
    """A square flown in a vertical plane, labelled 'wall': planar, by its flights alone."""
    rng = np.random.default_rng(0)
    flights = synthetic_behaviours(20, behaviours=("take_off", "hover"), random_state=0)
    side = np.linspace(0, 1, 20)
    square = np.concatenate(
        [
            np.column_stack([side, 0 * side]),
            np.column_stack([1 + 0 * side, side]),
            np.column_stack([1 - side, 1 + 0 * side]),
            np.column_stack([0 * side, 1 - side]),
        ]
    )
    for k in range(20):
        size = rng.uniform(2, 4)
        path = np.column_stack([size * square[:, 0], 2 + size * square[:, 1], 0 * square[:, 0]])
        path = path + rng.normal(0, 0.03, path.shape)
        times = np.arange(len(path)) * 0.1
        flights.append(JointTrack(times, path[:, None], ("vehicle",), label="wall", subject=str(k)))
    shapes = LibraryShapes().fit(
        prepare_flights(flights, RecogniserConfig()), [f.label for f in flights]
    )
    assert shapes.shapes_["wall"] is FlightShape.PLANAR
    assert shapes.shapes_["take_off"] is FlightShape.STROKE


def test_shapes_of_simple_paths():
    s = np.linspace(0, 1, 50)
    line = np.column_stack([s, 2 * s, 0 * s])
    assert shape_of(line, 0.5) is FlightShape.STROKE
    there_and_back = np.column_stack([np.sin(np.pi * s), 0 * s, 0 * s])
    assert shape_of(there_and_back, 0.5) is FlightShape.OTHER  # one direction, ends at its start
    helix = np.column_stack([np.cos(6 * s), 3 * s, np.sin(6 * s)])
    assert shape_of(helix, 0.5) is FlightShape.OTHER  # planar spread but not flat
    assert shape_of(0.1 * line, 0.5) is FlightShape.STILL
