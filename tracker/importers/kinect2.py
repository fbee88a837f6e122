"""Kinect v2 skeleton CSV as exported by Microsoft's LabanotationSuite.

Format
------
Comma-separated, one row per frame (~30 Hz): a timestamp in 100 ns ticks, then 25 Kinect
v2 joints (``JointType`` order, :data:`~tracker.importers._kinect.KINECT_V2_JOINTS`) x
(x, y, z in metres in Kinect camera space, tracking state 0 not tracked / 1 inferred /
2 tracked) = 101 values, each row ending with a trailing comma.

Choices
-------
* ``torso`` = ``SpineMid``; ``neck`` = ``SpineShoulder`` (between the shoulders, where
  Kinect v1's ``ShoulderCenter`` is), not v2's higher ``Neck``; ``hand_*`` = ``Hand*``
  (the palm), not ``HandTip*``.
* State 0 joints become ``NaN``; *inferred* joints (state 1) are kept, as the SDK's best
  estimate.
* Times are ticks / 1e7 seconds. The file carries no label or subject; ``label`` is left
  to the caller (:meth:`~recogniser.track.JointTrack.relabelled`).
"""

from __future__ import annotations

from pathlib import Path

from recogniser.joints import JOINTS
from recogniser.track import JointTrack

from ._kinect import KINECT_V2_JOINTS, V2_TO_CANONICAL, skeleton_to_canonical
from ._table import check_increasing, read_table

KINECT2_COLUMNS = 1 + 4 * len(KINECT_V2_JOINTS)
"""Values per row of a Kinect v2 CSV (not counting the trailing comma)."""

TICKS_PER_SECOND = 10_000_000


def load_kinect2(path: str | Path) -> JointTrack:
    """Load one Kinect v2 take as an unlabelled canonical track."""
    where = str(path)
    table = read_table(path, KINECT2_COLUMNS, sep=",")
    check_increasing(table[:, 0], where)
    joints = table[:, 1:].reshape(len(table), len(KINECT_V2_JOINTS), 4)
    tracked = joints[..., 3] != 0
    return JointTrack(
        table[:, 0] / TICKS_PER_SECOND,
        skeleton_to_canonical(joints[..., :3], tracked, KINECT_V2_JOINTS, V2_TO_CANONICAL),
        JOINTS,
        source=where,
    )
