"""MSR Action3D skeletons (Li, Zhang and Liu, CVPR workshops 2010).

Format
------
``aXX_sYY_eZZ_skeleton3D.txt`` (action ``XX``, subject ``YY``, take ``ZZ``): whitespace-
separated, four values a row (x, y, z in metres, Kinect skeleton space, and a confidence),
**20 rows per frame**, no header and no frame id. The joint order is *not* the Kinect SDK's
(:data:`MSR_JOINTS`); the frame rate is 15 fps. A frame whose 80 values are all zero has no
skeleton.

Choices
-------
* Times are ``frame / 15`` seconds; frames without a skeleton are **dropped**, leaving a gap
  in ``times`` (as :mod:`~tracker.importers.msrc12` does). The confidence column is not a
  tracking flag (the derived joints read 0 in most frames, the limbs 1), so every stored joint
  counts as tracked and no joint is ever ``NaN`` in a frame with a skeleton.
* ``head``, shoulders, elbows, wrists and hands are the file's own joints.
* ``torso`` and ``neck`` are **rebuilt** from the measured shoulders and hips, because the
  file's derived joints sit elsewhere than the Kinect SDK's: its ``Spine`` is about a third of
  the way from the shoulder midpoint to the hip midpoint and ~10 cm *behind* that line, its
  ``ShoulderCenter`` ~9 cm *in front* of the shoulders and only ~5 cm above them (medians over
  the a01/a09 takes of s01, s03, s05). MSRC-12 and UTKinect, which the recogniser's gates
  were chosen on, put ``Spine`` on the line, 0.63 of the way down (median), and
  ``ShoulderCenter`` ~10 cm straight above the shoulder midpoint (0.26-0.31 of the
  shoulder-hip distance). So here ``torso = S + 0.63 (H - S)`` and
  ``neck = S + 0.28 (S - H)``, with ``S`` and ``H`` the shoulder and hip midpoints: the same
  gesture gives the same body-relative hand from either dataset.
* ``label`` is the action as ``"a09 draw circle"`` (:data:`ACTIONS`), ``subject`` ``"s03"``.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from recogniser.joints import JOINTS, kinect_to_canonical
from recogniser.track import JointTrack, RecordingError

from ._kinect import LIMBS
from ._table import read_table

FRAME_RATE = 15.0
"""Frames per second (the paper; a jogging stride of 10 frames is 180 steps a minute)."""

MSR_JOINTS: tuple[str, ...] = (
    "ShoulderLeft",
    "ShoulderRight",
    "ShoulderCenter",
    "Spine",
    "HipLeft",
    "HipRight",
    "HipCenter",
    "ElbowLeft",
    "ElbowRight",
    "WristLeft",
    "WristRight",
    "HandLeft",
    "HandRight",
    "KneeLeft",
    "KneeRight",
    "AnkleLeft",
    "AnkleRight",
    "FootLeft",
    "FootRight",
    "Head",
)
"""The files' joint order (the dataset's ``body_model``; joint 13 is the moving hand in
one-armed actions, which the subjects made with their right arm)."""

MSR_COLUMNS = 4
"""Values per row: x, y, z, confidence."""

ACTIONS: dict[int, str] = {
    1: "a01 high arm wave",
    2: "a02 horizontal arm wave",
    3: "a03 hammer",
    4: "a04 hand catch",
    5: "a05 forward punch",
    6: "a06 high throw",
    7: "a07 draw x",
    8: "a08 draw tick",
    9: "a09 draw circle",
    10: "a10 hand clap",
    11: "a11 two hand wave",
    12: "a12 side-boxing",
    13: "a13 bend",
    14: "a14 forward kick",
    15: "a15 side kick",
    16: "a16 jogging",
    17: "a17 tennis swing",
    18: "a18 tennis serve",
    19: "a19 golf swing",
    20: "a20 pick up & throw",
}
"""Action number -> label."""

CIRCLE_ACTION = ACTIONS[9]
"""Real people drawing circles in the air with one hand: the dataset's real circle mimes."""

TORSO_FRACTION = 0.63
"""Where the Kinect SDK's ``Spine`` sits from the shoulder midpoint to the hip midpoint."""

NECK_FRACTION = 0.28
"""How far above the shoulder midpoint the SDK's ``ShoulderCenter`` sits, in shoulder-hip
distances."""

_NAME = re.compile(r"^a(\d+)_(s\d+)_(e\d+)_skeleton3D\.txt$", re.IGNORECASE)
_MEASURED = {"head": "Head", **LIMBS}  # what this skeleton measures (torso, neck derived)


def load_msr_action3d(path: str | Path) -> JointTrack:
    """Load one MSR Action3D take as a canonical track.

    Parameters
    ----------
    path : path
        ``aXX_sYY_eZZ_skeleton3D.txt`` (the name gives label and subject; any other name
        loads with neither).

    Returns
    -------
    JointTrack
        The frames with a skeleton, joints :data:`recogniser.joints.JOINTS`, 15 fps times.
    """
    where = str(path)
    table = read_table(path, MSR_COLUMNS)
    if len(table) % len(MSR_JOINTS):
        raise RecordingError(
            f"{len(table)} rows is not a whole number of {len(MSR_JOINTS)}-joint frames "
            f"(the last frame has {len(table) % len(MSR_JOINTS)} rows)",
            where,
        )
    xyz = table[:, :3].reshape(-1, len(MSR_JOINTS), 3)
    has_skeleton = (xyz != 0).any(axis=(1, 2))
    if not has_skeleton.any():
        raise RecordingError("no frame has a skeleton (all joints are zero)", where)
    frames = np.flatnonzero(has_skeleton)
    canonical = kinect_to_canonical(xyz[frames])
    positions = np.empty((len(frames), len(JOINTS), 3))
    for joint, msr in _MEASURED.items():
        positions[:, JOINTS.index(joint)] = canonical[:, MSR_JOINTS.index(msr)]
    shoulders = _midpoint(canonical, "ShoulderLeft", "ShoulderRight")
    hips = _midpoint(canonical, "HipLeft", "HipRight")
    positions[:, JOINTS.index("torso")] = shoulders + TORSO_FRACTION * (hips - shoulders)
    positions[:, JOINTS.index("neck")] = shoulders + NECK_FRACTION * (shoulders - hips)
    label, subject = _parse_name(Path(path))
    return JointTrack(
        frames / FRAME_RATE, positions, JOINTS, label=label, subject=subject, source=where
    )


def is_msr_action3d(first_line: str) -> bool:
    """Whether a file whose first line is ``first_line`` looks like an MSR Action3D take:
    four numbers (a notes file with four words is not)."""
    fields = first_line.split()
    if len(fields) != MSR_COLUMNS:
        return False
    try:
        [float(field) for field in fields]
    except ValueError:
        return False
    return True


def _midpoint(xyz: np.ndarray, a: str, b: str) -> np.ndarray:
    return 0.5 * (xyz[:, MSR_JOINTS.index(a)] + xyz[:, MSR_JOINTS.index(b)])


def _parse_name(path: Path) -> tuple[str | None, str | None]:
    match = _NAME.match(path.name)
    if match is None:
        return None, None
    return ACTIONS.get(int(match.group(1))), match.group(2).lower()
