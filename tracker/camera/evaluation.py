"""2D accuracy against human-annotated joints: the JHMDB clip, per-joint error and PCK.

JHMDB's puppet annotation (``joint_positions.mat``: ``pos_img``, 2 x 15 x frames, pixels)
orders its joints neck, belly, face, right shoulder, left shoulder, right hip, left hip,
right elbow, left elbow, right knee, left knee, right wrist, left wrist, right ankle, left
ankle (the subject's own sides, as ours). Compared joints: ``head`` with JHMDB's face,
``neck``, shoulders, elbows and wrists.

* **Mean error** per joint: the mean pixel distance over the frames where the tracker
  reports the joint; ``coverage`` says in how many frames it did.
* **PCK@alpha** per joint: the fraction of *all* annotated frames where the reported joint
  is within ``alpha`` times the torso diameter (the distance from the left shoulder to the
  right hip, per frame, as in FLIC/LSP's PCK) of the annotation; a joint not reported
  counts as a miss, so a tracker cannot score by staying silent.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from recogniser.joints import JOINTS

# The intel_asl_gestures clips split by the person and clothes in them: the front end's
# settings were chosen looking at the tuning clips only (the woman in the orange hoodie,
# the man in the grey T-shirt); tests and benchmarks judge it on the held-out ones (the
# skull hoodie, the patterned and the plaid shirts).
ASL_TUNING = ("bird", "book", "learn", "milk", "please", "school", "sorry", "thanks", "walk")
ASL_HELD_OUT = (
    "again",
    "brother",
    "eat",
    "help",
    "hungry",
    "night",
    "no",
    "sister",
    "student",
    "want",
    "yes",
)

JHMDB_JOINTS = (
    "neck",
    "belly",
    "face",
    "shoulder_right",
    "shoulder_left",
    "hip_right",
    "hip_left",
    "elbow_right",
    "elbow_left",
    "knee_right",
    "knee_left",
    "wrist_right",
    "wrist_left",
    "ankle_right",
    "ankle_left",
)
# pantomime joint -> JHMDB joint
COMPARED = {
    "head": "face",
    "neck": "neck",
    "shoulder_left": "shoulder_left",
    "shoulder_right": "shoulder_right",
    "elbow_left": "elbow_left",
    "elbow_right": "elbow_right",
    "wrist_left": "wrist_left",
    "wrist_right": "wrist_right",
}


def read_jhmdb(path: str | Path) -> np.ndarray:
    """JHMDB image joints ``(frames, 15, 2)`` (pixels) from ``joint_positions.mat``."""
    from scipy.io import loadmat

    positions = loadmat(str(path))["pos_img"]  # (2, 15, frames)
    return np.transpose(positions, (2, 1, 0)).astype(float)


def compare_2d(predicted: np.ndarray, annotated: np.ndarray, alpha: float = 0.2) -> dict:
    """Per compared joint: mean error (px), coverage and PCK@``alpha``.

    Parameters
    ----------
    predicted : ndarray (frames, len(JOINTS), 2)
        The tracker's pixels (:attr:`BodyPose.pixels`), NaN where not reported.
    annotated : ndarray (frames, 15, 2)
        :func:`read_jhmdb`'s joints for the same frames.

    Returns
    -------
    dict
        ``{joint: {"mean_px", "coverage", "pck"}}`` and ``"all"`` pooled over the joints.
    """
    predicted = np.asarray(predicted, float)
    annotated = np.asarray(annotated, float)
    if len(predicted) != len(annotated):
        raise ValueError(f"{len(predicted)} predicted frames for {len(annotated)} annotated")
    shoulder_left = annotated[:, JHMDB_JOINTS.index("shoulder_left")]
    hip_right = annotated[:, JHMDB_JOINTS.index("hip_right")]
    torso = np.linalg.norm(shoulder_left - hip_right, axis=1)
    result: dict = {}
    pooled_errors, pooled_hits, pooled_reported = [], [], []
    for ours, theirs in COMPARED.items():
        error = np.linalg.norm(
            predicted[:, JOINTS.index(ours)] - annotated[:, JHMDB_JOINTS.index(theirs)], axis=1
        )
        reported = np.isfinite(error)
        hit = reported & (np.where(reported, error, np.inf) <= alpha * torso)
        result[ours] = {
            "mean_px": float(error[reported].mean()) if reported.any() else float("nan"),
            "coverage": float(reported.mean()),
            "pck": float(hit.mean()),
        }
        pooled_errors.append(error[reported])
        pooled_hits.append(hit)
        pooled_reported.append(reported)
    errors = np.concatenate(pooled_errors)
    result["all"] = {
        "mean_px": float(errors.mean()) if len(errors) else float("nan"),
        "coverage": float(np.concatenate(pooled_reported).mean()),
        "pck": float(np.concatenate(pooled_hits).mean()),
    }
    return result


HANDS = ("hand_left", "hand_right")


def hand_agreement(candidate: np.ndarray, reference: np.ndarray) -> dict:
    """How often a tracker's hands sit where a reference tracker's are, in shoulder widths.

    Both are ``(frames, len(JOINTS), 2)`` pixels (:attr:`BodyPose.pixels`, NaN where not
    reported). A *hand-frame* is one hand in one frame that both report while the reference
    also has both shoulders (its shoulder width is the unit: a person's size in the image,
    near or far). Returns:

    * ``hand_frames``; ``within_half`` and ``beyond_one``: the share of them with the
      candidate's hand within half a shoulder width of the reference's, and more than one
      away (a hand on the wrong thing);
    * ``coverage``: the share of the reference's hand-frames the candidate reports at all
      (a tracker cannot agree by saying nothing without this showing it);
    * ``unconfirmed``: hands the candidate reports where the reference sees no person's hand.
    """
    candidate = np.asarray(candidate, float)
    reference = np.asarray(reference, float)
    if candidate.shape != reference.shape:
        raise ValueError(f"candidate {candidate.shape} and reference {reference.shape} differ")
    left, right = JOINTS.index("shoulder_left"), JOINTS.index("shoulder_right")
    width = np.linalg.norm(reference[:, left] - reference[:, right], axis=1)
    distances, referenced, unconfirmed = [], 0, 0
    for hand in HANDS:
        j = JOINTS.index(hand)
        ours = np.isfinite(candidate[:, j]).all(axis=1)
        theirs = np.isfinite(reference[:, j]).all(axis=1) & np.isfinite(width) & (width > 0)
        referenced += int(theirs.sum())
        unconfirmed += int((ours & ~np.isfinite(reference[:, j]).all(axis=1)).sum())
        both = ours & theirs
        distances.append(
            np.linalg.norm(candidate[both, j] - reference[both, j], axis=1) / width[both]
        )
    d = np.concatenate(distances)
    n = len(d)
    return {
        "hand_frames": n,
        "within_half": float((d <= 0.5).mean()) if n else float("nan"),
        "beyond_one": float((d > 1.0).mean()) if n else float("nan"),
        "coverage": n / referenced if referenced else float("nan"),
        "unconfirmed": unconfirmed,
    }


def person_agreement(candidate: np.ndarray, reference: np.ndarray, tracked: np.ndarray) -> dict:
    """Frames a tracker calls tracked, and how many of them are on the reference's person.

    ``tracked`` ``(frames,)`` is the candidate's claim; a claimed frame is *on the person*
    when its head (else neck) is within one reference shoulder width of the reference's
    head (else neck). Returns ``tracked`` (share of frames claimed), ``on_person`` (share
    of claimed frames the reference confirms) and ``reference_tracked`` (share of frames the
    reference has a person with shoulders in).
    """
    candidate = np.asarray(candidate, float)
    reference = np.asarray(reference, float)
    tracked = np.asarray(tracked, bool)
    left, right = JOINTS.index("shoulder_left"), JOINTS.index("shoulder_right")
    width = np.linalg.norm(reference[:, left] - reference[:, right], axis=1)

    def anchor(pixels: np.ndarray) -> np.ndarray:
        head, neck = pixels[:, JOINTS.index("head")], pixels[:, JOINTS.index("neck")]
        return np.where(np.isfinite(head).all(axis=1)[:, None], head, neck)

    distance = np.linalg.norm(anchor(candidate) - anchor(reference), axis=1) / width
    confirmed = tracked & np.isfinite(distance) & (np.nan_to_num(distance, nan=np.inf) <= 1.0)
    return {
        "tracked": float(tracked.mean()) if len(tracked) else float("nan"),
        "on_person": float(confirmed.sum() / tracked.sum()) if tracked.any() else float("nan"),
        "reference_tracked": float(np.isfinite(width).mean()) if len(width) else float("nan"),
    }
