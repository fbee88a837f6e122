"""Pose priors from recorded 3D skeletons: person frame, retargeting, even coverage, projection.

The thesis trains its motion model on Kinect poses projected into the image, extends them
by retargeting to other skeletons and covers the pose space evenly with Poisson disk
sampling (seed abstract; method.md section 4). Here, for each recorded frame:

1. **Person frame** (:func:`person_frame`): each sequence is turned about the vertical so
   the person faces +z (their median shoulder line along x) and moved so their median
   mid-spine is at the origin. MSRC-12's Kinect was level to within ~2 degrees (measured on
   every tenth sequence), so its y axis is taken as vertical.
2. **Arms** (:func:`arm_poses`): the right arm's joints as they are and the left arm's
   mirrored (``x -> -x``), so that both become right arms (:mod:`.layout`).
3. **Retargeting** (:func:`retarget`): every bone is scaled about its parent joint, down
   the tree from the mid-spine, by a body scale times a per-bone-group factor
   (:class:`BodyScales`), keeping the recorded directions.
4. **Even coverage** (:func:`poisson_disk_subsample`): poses closer than a radius to an
   already kept pose are dropped, so that the hours spent standing at rest do not outweigh
   the rarer poses in the mixture.
5. **Projection** (:func:`project_arms`): each pose through its own random virtual camera
   (:class:`.projection.CameraSampler`) into a state vector (:mod:`.layout`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from recogniser.joints import JOINTS

from .layout import ARM_JOINTS, canonical_columns, to_state
from .projection import CameraSampler, project_many

_J = {name: index for index, name in enumerate(JOINTS)}

ARM_BONES: tuple[tuple[str, str, str], ...] = (
    # (joint, parent, bone group), parents before children
    ("neck", "torso", "spine"),
    ("head", "neck", "head"),
    ("shoulder", "neck", "shoulder"),
    ("elbow", "shoulder", "upper_arm"),
    ("wrist", "elbow", "forearm"),
    ("hand", "wrist", "hand"),
)
"""The arm state's kinematic tree, rooted at the torso (mid-spine)."""

BONE_GROUPS: tuple[str, ...] = ("spine", "head", "shoulder", "upper_arm", "forearm", "hand")


@dataclass(frozen=True)
class BodyScales:
    """Random body sizes: a uniform overall scale times an independent uniform factor per
    bone group (proportions). The defaults span about 1.50-2.00 m people around MSRC-12's
    adults (x 0.85-1.15) with +-8 % proportions."""

    overall: tuple[float, float] = (0.85, 1.15)
    proportion: float = 0.08

    def sample(self, n: int, rng: np.random.Generator) -> np.ndarray:
        """Bone-group scale factors ``(n, len(BONE_GROUPS))``."""
        overall = rng.uniform(*self.overall, (n, 1))
        return overall * rng.uniform(1 - self.proportion, 1 + self.proportion, (n, 6))


def person_frame(positions: np.ndarray) -> np.ndarray:
    """A sequence ``(T, len(JOINTS), 3)`` in the person frame: facing +z, mid-spine at 0.

    The heading is the median over the sequence (the person may turn within it; that
    turning is kept), found from the shoulder line ``left - right`` (the subject's left
    shoulder has the larger canonical x when they face the camera).
    """
    positions = np.asarray(positions, float)
    line = positions[:, _J["shoulder_left"]] - positions[:, _J["shoulder_right"]]
    heading = np.nanmedian(np.arctan2(-line[:, 2], line[:, 0]))
    if not np.isfinite(heading):
        raise ValueError("no frame has both shoulders: cannot find the person's heading")
    c, s = np.cos(heading), np.sin(heading)
    # Rotate about y by the heading so the shoulder line lands on +x, then centre.
    R = np.array([[c, 0.0, -s], [0.0, 1.0, 0.0], [s, 0.0, c]])
    turned = positions @ R.T
    return turned - np.nanmedian(turned[:, _J["torso"]], axis=0)


def arm_poses(positions: np.ndarray) -> np.ndarray:
    """Both arms of each frame as right-arm poses ``(2, T, 7, 3)``: right, then left mirrored.

    Frames where any joint of an arm is missing stay NaN; callers drop them.
    """
    right = positions[:, canonical_columns("right")]
    left = positions[:, canonical_columns("left")] * np.array([-1.0, 1.0, 1.0])
    return np.stack([right, left])


def retarget(poses: np.ndarray, scales: np.ndarray) -> np.ndarray:
    """Arm poses ``(n, 7, 3)`` with every bone scaled by ``scales (n, 6)`` (per bone group).

    Each joint keeps the direction from its parent; its distance becomes the recorded
    distance times its group's factor. The torso (root) stays where it is.
    """
    poses = np.asarray(poses, float)
    out = poses.copy()
    index = {name: i for i, name in enumerate(ARM_JOINTS)}
    for joint, parent, group in ARM_BONES:
        j, p = index[joint], index[parent]
        bone = poses[:, j] - poses[:, p]
        out[:, j] = out[:, p] + bone * scales[:, BONE_GROUPS.index(group), None]
    return out


def poisson_disk_subsample(
    points: np.ndarray, radius: float, rng: np.random.Generator
) -> np.ndarray:
    """Indices of a subset of ``points (n, D)`` no two closer than ``radius``, covering all.

    Greedy sample elimination in a random order: keep a point, drop every point within
    ``radius`` of it, move on to the next point not yet dropped. The kept set is a maximal
    Poisson disk set: pairwise at least ``radius`` apart (distances equal to it count as
    close), and every dropped point lies within ``radius`` of a kept one.
    """
    points = np.asarray(points, float)
    tree = cKDTree(points)
    dropped = np.zeros(len(points), dtype=bool)
    kept = []
    for i in rng.permutation(len(points)):
        if dropped[i]:
            continue
        kept.append(i)
        dropped[tree.query_ball_point(points[i], radius)] = True
    return np.sort(np.array(kept, dtype=int))


def project_arms(
    poses: np.ndarray,
    K: np.ndarray,
    depth_scale: float,
    cameras: CameraSampler,
    rng: np.random.Generator,
    *,
    image_size: tuple[int, int],
    margin: float = 20.0,
    extra: np.ndarray | None = None,
) -> tuple[np.ndarray, ...]:
    """State vectors of arm poses, each seen by its own random virtual camera.

    Parameters
    ----------
    poses : array (n, 7, 3)
        Person-frame arm poses.
    K, depth_scale
        The model camera's intrinsic matrix and the depth unit (:mod:`.layout`).
    cameras, rng
        The virtual camera ranges, and the generator they are drawn with.
    image_size : (width, height)
        A view counts only if the head and neck are inside the image by ``margin`` pixels
        (the front end needs the face) and every joint is in front of the camera. Hands
        may leave the picture.
    extra : array (m, n, 7, 3), optional
        Further poses seen by the *same* cameras (the next frame of a pair).

    Returns
    -------
    states : array (n_valid, 21)
        One state per valid view, and, with ``extra``, its ``m`` states ``(m, n_valid, 21)``
        after it.
    """
    poses = np.asarray(poses, float)
    R, t = cameras.sample(poses[:, ARM_JOINTS.index("torso")], rng)
    pixels, depth = project_many(poses, K, R, t)
    width, height = image_size
    face = pixels[:, [ARM_JOINTS.index("head"), ARM_JOINTS.index("neck")]]
    valid = (
        (face[..., 0] >= margin).all(axis=1)
        & (face[..., 0] <= width - 1 - margin).all(axis=1)
        & (face[..., 1] >= margin).all(axis=1)
        & (face[..., 1] <= height - 1 - margin).all(axis=1)
        & (depth > 0.3).all(axis=1)
    )
    states = to_state(pixels[valid], depth[valid], depth_scale)
    if extra is None:
        return (states,)
    others = []
    for more in np.asarray(extra, float):
        more_pixels, more_depth = project_many(more[valid], K, R[valid], t[valid])
        others.append(to_state(more_pixels, more_depth, depth_scale))
    return states, np.stack(others)
