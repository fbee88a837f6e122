"""pantomime's numeric core: from a joint track to a behaviour.

Imports numpy, scipy and scikit-learn only (a test enforces it): no I/O, no network, no
global state. See ``docs/method-choices.md`` for what the thesis leaves open and what we chose.
"""

from .joints import HANDS, JOINTS, VEHICLE
from .track import JointTrack, RecordingError

__all__ = ["HANDS", "JOINTS", "VEHICLE", "JointTrack", "RecordingError"]
