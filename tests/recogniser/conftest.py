"""Fixtures shared by the recogniser tests: one synthetic library and its fitted model."""

import pytest

from recogniser.behaviours import synthetic_behaviours
from recogniser.lean import LeanModel
from recogniser.pipeline import RecogniserConfig, fit_library


@pytest.fixture(scope="session")
def library():
    return synthetic_behaviours(60, random_state=0)


@pytest.fixture(scope="session")
def fitted(library):
    pipeline, config = fit_library(library, RecogniserConfig())
    return pipeline, config


@pytest.fixture(scope="session")
def lean_model(fitted):
    return LeanModel.from_pipeline(fitted[0])
