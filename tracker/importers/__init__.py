"""Importers of public motion datasets into canonical :class:`~recogniser.track.JointTrack`.

One module per dataset; each maps the sensor's joints onto :data:`recogniser.joints.JOINTS`
in the canonical frame, turns untracked joints into ``NaN`` and raises
:class:`~recogniser.track.RecordingError` (file, frame, problem) on a bad file. The choices
each importer makes are in its module docstring and in ``docs/recordings.md``.
"""

from ._kinect import KINECT_V1_JOINTS, KINECT_V2_JOINTS, V1_TO_CANONICAL, V2_TO_CANONICAL
from .kinect2 import KINECT2_COLUMNS, load_kinect2
from .msr_action3d import ACTIONS, CIRCLE_ACTION, MSR_JOINTS, load_msr_action3d
from .msrc12 import (
    GESTURES,
    MSRC12_COLUMNS,
    ActionPoint,
    load_msrc12,
    load_msrc12_action_points,
    msrc12_instances,
)
from .natops import load_natops, load_natops_array
from .utkinect import (
    UTKINECT_COLUMNS,
    Segment,
    load_utkinect,
    load_utkinect_labels,
    utkinect_segments,
)

__all__ = [
    "ACTIONS",
    "CIRCLE_ACTION",
    "GESTURES",
    "KINECT2_COLUMNS",
    "KINECT_V1_JOINTS",
    "KINECT_V2_JOINTS",
    "MSRC12_COLUMNS",
    "MSR_JOINTS",
    "UTKINECT_COLUMNS",
    "V1_TO_CANONICAL",
    "V2_TO_CANONICAL",
    "ActionPoint",
    "Segment",
    "load_kinect2",
    "load_msr_action3d",
    "load_msrc12",
    "load_msrc12_action_points",
    "load_natops",
    "load_natops_array",
    "load_utkinect",
    "load_utkinect_labels",
    "msrc12_instances",
    "utkinect_segments",
]
