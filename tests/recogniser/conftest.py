"""Fixtures shared by the recogniser tests: one synthetic library and its fitted model."""

import pytest

from contract.fitted import shipped_rejection
from recogniser.model import BehaviourModel
from recogniser.pipeline import RecogniserConfig, fit_library
from recogniser.synthetic_flights import synthetic_behaviours


@pytest.fixture(scope="session")
def library():
    return synthetic_behaviours(60, random_state=0)


@pytest.fixture(scope="session")
def fitted(library):
    pipeline, config = fit_library(library, RecogniserConfig())
    return pipeline, config


@pytest.fixture(scope="session")
def model(fitted):
    return BehaviourModel.from_pipeline(fitted[0]).with_rejection(shipped_rejection())
