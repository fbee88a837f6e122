"""Settings: defaults < TOML file < environment < explicit overrides, strict values, and the
recogniser's configuration as part of the one validated settings object."""

from __future__ import annotations

import pytest
from pydantic import ValidationError

from recogniser.pipeline import RecogniserConfig
from service.settings import ServiceSettings, load_settings


@pytest.fixture
def toml(tmp_path):
    def write(text: str):
        path = tmp_path / "service.toml"
        path.write_text(text)
        return path

    return write


def test_an_environment_value_equal_to_the_default_still_overrides_the_file(toml, monkeypatch):
    path = toml("gesture_control = true\nmax_users = 4\n")
    assert load_settings(path).gesture_control is True
    monkeypatch.setenv("PANTOMIME_GESTURE_CONTROL", "false")  # false is also the default
    monkeypatch.setenv("PANTOMIME_MAX_USERS", "16")  # so is 16
    settings = load_settings(path)
    assert settings.gesture_control is False
    assert settings.max_users == 16


def test_precedence_is_defaults_file_environment_overrides(toml, monkeypatch):
    path = toml('library = "from-file"\nport = 8100\nstall_s = 0.5\n')
    monkeypatch.setenv("PANTOMIME_PORT", "8200")
    monkeypatch.setenv("PANTOMIME_STALL_S", "0.7")
    settings = load_settings(path, stall_s=0.9)
    assert settings.library == "from-file"  # file over default
    assert settings.port == 8200  # environment over file
    assert settings.stall_s == 0.9  # override over environment
    assert settings.max_height_m == ServiceSettings.model_fields["max_height_m"].default


@pytest.mark.parametrize("text", ["yes", "on", "1", "Y", "enabled", ""])
def test_booleans_are_true_or_false_only(text, monkeypatch):
    monkeypatch.setenv("PANTOMIME_GESTURE_CONTROL", text)
    with pytest.raises(ValidationError, match="gesture_control"):
        load_settings()


@pytest.mark.parametrize("text", ["true", "True", "TRUE"])
def test_true_is_true(text, monkeypatch):
    monkeypatch.setenv("PANTOMIME_GESTURE_CONTROL", text)
    assert load_settings().gesture_control is True


def test_a_string_in_the_file_is_not_a_boolean(toml):
    with pytest.raises(ValidationError, match="gesture_control"):
        load_settings(toml('gesture_control = "yes"\n'))


@pytest.mark.parametrize(
    ("field", "text"),
    [("takeoff_height_m", "inf"), ("stall_s", "nan"), ("geofence_radius_m", "Infinity")],
)
def test_numbers_must_be_finite(field, text, monkeypatch):
    monkeypatch.setenv(f"PANTOMIME_{field.upper()}", text)
    with pytest.raises(ValidationError, match=field):
        load_settings()


def test_an_unknown_key_in_the_file_is_an_error_not_ignored(toml):
    with pytest.raises(ValidationError, match="gesture_contol"):
        load_settings(toml("gesture_contol = true\n"))


def test_a_missing_file_is_an_error(tmp_path):
    with pytest.raises(OSError):
        load_settings(tmp_path / "nope.toml")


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
