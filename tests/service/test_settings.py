"""The recogniser's configuration is part of the service's one validated settings object."""

from __future__ import annotations

import pytest
from pydantic import ValidationError

from recogniser.pipeline import RecogniserConfig
from service.settings import ServiceSettings, load_settings


def test_the_recogniser_is_configured_from_the_settings_file_and_environment(tmp_path, monkeypatch):
    assert ServiceSettings().recogniser == RecogniserConfig()
    path = tmp_path / "service.toml"
    path.write_text("[recogniser]\nvotes = 5\nhop = 0.05\n")
    settings = load_settings(path)
    assert isinstance(settings.recogniser, RecogniserConfig)
    assert (settings.recogniser.votes, settings.recogniser.hop) == (5, 0.05)
    assert settings.recogniser.window == RecogniserConfig().window  # the rest default
    monkeypatch.setenv("PANTOMIME_RECOGNISER", '{"votes": 3}')
    assert load_settings().recogniser.votes == 3


@pytest.mark.parametrize("bad", [{"votes": 0}, {"enter_threshold": 2.0}, {"no_such_field": 1}])
def test_a_bad_recogniser_setting_is_refused_when_the_settings_load(bad):
    with pytest.raises(ValidationError, match=next(iter(bad))):
        ServiceSettings(recogniser=bad)
