"""Fixtures shared by the service's tests."""

from __future__ import annotations

import pytest

from contract.fitted import shipped_rejection
from recogniser.model import BehaviourModel
from recogniser.pipeline import fit_library
from recogniser.synthetic_flights import synthetic_behaviours


@pytest.fixture(scope="module")
def model():
    """A small synthetic library's model and config, as ``serving``'s keyword arguments (a
    module may define its own)."""
    pipeline, config = fit_library(synthetic_behaviours(60, random_state=0))
    model = BehaviourModel.from_pipeline(pipeline).with_rejection(shipped_rejection())
    return {"model": model, "config": config}
