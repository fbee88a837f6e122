"""User ids are one key chunk: nothing that could widen a subscription, nothing trailing."""

from __future__ import annotations

import pytest

from contract import keys


@pytest.mark.parametrize("user", ["alice", "a", "A-b_9", "x" * 64])
def test_good_user_ids(user: str) -> None:
    assert keys.check_user(user) == user
    assert keys.user_of(keys.joints(user)) == user


@pytest.mark.parametrize(
    "user",
    ["alice\n", "alice\r\n", "\nalice", "", "x" * 65, "a/b", "a*", "a$b", "al ice", "control", "é"],
)
def test_bad_user_ids_are_refused(user: str) -> None:
    with pytest.raises(ValueError, match="user id"):
        keys.check_user(user)
    assert keys.user_of(f"pantomime/{user}/joints") is None
