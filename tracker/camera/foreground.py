"""The foreground: what moves against a learnt background (OpenCV's MOG2).

Model: a per-pixel mixture of Gaussians over colour (Zivkovic's MOG2, ``history`` frames,
Mahalanobis threshold ``var_threshold``, shadows not detected: that halves its cost and a
shadow is not skin anyway). MOG2 marks mostly the edges of a moving hand (its inside is
uniform), so the mask is dilated by ``dilate`` pixels to cover the hand.

The thesis back-projects skin on the foreground only. We weight instead:
foreground pixels 1, background ``background_weight`` (default 0.5). A person in view
from the first frame is learnt as background, and so would a hand held still (a hover
mime) be after a few seconds; with a hard mask those hands vanish. Weighted, background
skin needs a stronger colour match to pass the hand threshold, so skin-coloured furniture
stays out while a still hand stays in. ``background_weight=0`` is the thesis's hard mask.
"""

from __future__ import annotations

import cv2
import numpy as np


class Foreground:
    """MOG2 foreground as a weight map for the skin likelihood.

    Parameters
    ----------
    history : int
        Frames the background model remembers.
    var_threshold : float
        Squared Mahalanobis distance above which a pixel is foreground.
    dilate : int
        Dilation radius (pixels of the image given to :meth:`apply`).
    background_weight : float
        Weight of background pixels, in [0, 1].
    """

    def __init__(
        self,
        history: int = 300,
        var_threshold: float = 16.0,
        dilate: int = 2,
        background_weight: float = 0.5,
    ) -> None:
        if not 0.0 <= background_weight <= 1.0:
            raise ValueError(f"background_weight must be in [0, 1], got {background_weight}")
        self.history = int(history)
        self.var_threshold = float(var_threshold)
        self.dilate = int(dilate)
        self.background_weight = float(background_weight)
        self.reset()

    def reset(self) -> None:
        self._model = cv2.createBackgroundSubtractorMOG2(
            history=self.history, varThreshold=self.var_threshold, detectShadows=False
        )
        size = 2 * self.dilate + 1
        self._kernel = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (size, size))

    def apply(self, image: np.ndarray) -> np.ndarray:
        """Learn from ``image`` (BGR) and return its foreground mask (uint8, 0 or 255)."""
        mask = self._model.apply(image)
        if self.dilate > 0:
            mask = cv2.dilate(mask, self._kernel)
        return mask

    def weigh(self, likelihood: np.ndarray, mask: np.ndarray) -> np.ndarray:
        """``likelihood`` (uint8) scaled by 1 on the foreground, ``background_weight`` off it."""
        if self.background_weight >= 1.0:
            return likelihood
        background = cv2.convertScaleAbs(likelihood, alpha=self.background_weight)
        return np.where(mask > 0, likelihood, background)
