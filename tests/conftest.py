"""Fixtures shared by every test package."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

REPO_ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture(scope="session")
def shared_data() -> Path:
    """The shared folder of real recorded datasets (never copied into the repo).

    ``$PANTOMIME_SHARED_DATA`` if set, else ``<repo root>/../shared/data``; tests that need
    it are skipped when it is absent.
    """
    path = Path(os.environ.get("PANTOMIME_SHARED_DATA", REPO_ROOT.parent / "shared" / "data"))
    if not path.is_dir():
        pytest.skip(
            f"shared data not found at {path}; set PANTOMIME_SHARED_DATA to the folder "
            "holding MSRC12/, UTKinect_Action3D/, NATOPS_UEA/..."
        )
    return path
