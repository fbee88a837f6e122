"""Skin-coloured background: regions that look like skin but do not move with the arms.

A monitor's warm glow, a wooden door, a print on a shirt or a lamp is skin-coloured to
the colour model (:mod:`.skin`) and, where it flickers or the camera's exposure drifts,
sometimes even "moving" to MOG2 (:mod:`.foreground`). Such a region touching an arm makes
the arm's blob run on into it and the blob's far end lands on the furniture; on its own it
is a blob a lost hand can be picked up on. Hands are not there for long: they move with
the arm.

Model: a per-pixel *persistence* ``p`` in [0, 1] of the skin mask, updated every frame as
``p = (1 - a) p + a s`` where ``s`` is 1 on a skin pixel that is neither on the foreground
nor near a tracked hand, 0 elsewhere (a pixel near a tracked hand keeps its value: a hand
held still for a hover must not become background). ``a`` is ``1 / (n + 1)`` for the
first frames (a running mean: furniture is known within a few frames) and at least
``1 / (fps * memory_s)`` after. A pixel with ``p >= threshold`` is *static skin*: its
skin likelihood is set to 0 before blobs are found, so neither a hand's blob nor a new
hand can land on it. A hand moving in front of static skin is lost there (said as "hand
lost", never a wrong hand) and found again when it leaves.
"""

from __future__ import annotations

import cv2
import numpy as np


class StaticSkin:
    """Persistence of skin pixels that are not hands (module docstring).

    Parameters
    ----------
    memory_s : float
        Time constant of the persistence after the first frames, seconds.
    threshold : float
        Persistence from which a pixel is background.
    hand_radius : float
        Face heights around a tracked hand that are never learnt as background.
    skin_level : int
        Weighted skin likelihood (0..255) from which a pixel counts as skin here.
    """

    def __init__(
        self,
        memory_s: float = 2.0,
        threshold: float = 0.6,
        hand_radius: float = 1.0,
        skin_level: int = 60,
    ) -> None:
        self.memory_s = float(memory_s)
        self.threshold = float(threshold)
        self.hand_radius = float(hand_radius)
        self.skin_level = int(skin_level)
        self.reset()

    def reset(self) -> None:
        self._persistence: np.ndarray | None = None
        self._frames = 0
        self._last_time: float | None = None

    @property
    def persistence(self) -> np.ndarray | None:
        return self._persistence

    def update(
        self,
        likelihood: np.ndarray,
        foreground: np.ndarray,
        hands: list[np.ndarray],
        face_height: float,
        time: float,
    ) -> np.ndarray:
        """Learn from this frame; return the mask (uint8 0/255) of static skin.

        ``likelihood`` and ``foreground`` are the work image's; ``hands`` the tracked
        hands' predicted points and ``face_height`` in its pixels.
        """
        skin = (likelihood >= self.skin_level) & (foreground == 0)
        target = skin.astype(np.float32)
        if self._persistence is None or self._persistence.shape != likelihood.shape:
            self._persistence = np.zeros(likelihood.shape, np.float32)
            self._frames = 0
        dt = 1 / 30 if self._last_time is None else max(time - self._last_time, 1e-3)
        self._last_time = time
        rate = max(1.0 / (self._frames + 1), min(dt / self.memory_s, 1.0))
        self._frames += 1
        keep = np.zeros(likelihood.shape, np.uint8)
        radius = max(round(self.hand_radius * face_height), 1)
        for hand in hands:
            if np.isfinite(hand).all():
                cv2.circle(keep, (round(float(hand[0])), round(float(hand[1]))), radius, 1, -1)
        old = self._persistence
        updated = cv2.addWeighted(old, 1.0 - rate, target, rate, 0.0)
        self._persistence = np.where(keep > 0, old, updated)
        return (self._persistence >= self.threshold).astype(np.uint8) * 255
