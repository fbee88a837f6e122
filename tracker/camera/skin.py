"""The skin colour model: a Lab a/b histogram learnt from the face, back-projected.

Model (method.md section 4, with two choices of ours, both measured on the tuning clips):

* Colour: the a and b channels of CIE Lab (OpenCV's 8-bit Lab, a and b offset by 128), so
  brightness (shading, a lamp's distance) does not change a pixel's colour.
* Sample: the central half of the face box (width and height halved about its centre),
  which is skin with little hair, eye or background.
* Histogram: 35 x 35 bins (the thesis's size) over a = b = 96..175 rather than 0..255.
  Over the full range a bin is 7.3 levels wide; faces here sit at a ≈ 130-137,
  b ≈ 131-140 and the white walls and grey clothes at a ≈ 123, b ≈ 128: one or two bins
  apart. 2.3 levels per bin keep them apart. Colours outside the range (saturated
  blues, greens, purples) are never skin and get probability 0.
* Update: ``H = 0.95 H + 0.05 H_new`` per face measurement (the thesis's rate), so lighting
  changes are followed within a few seconds while one bad face box does little harm.
* Back-projection: the *ratio* ``H_face / H_frame`` (Bayes' rule: ``P(skin | colour)`` is
  proportional to ``P(colour | skin) / P(colour)``), with the frame histogram updated at
  the same rate, then scaled to 0..255. Colours that fill the frame (a wall, a shirt near
  skin in colour) are damped; the plain face histogram lit up a grey-and-white shirt print
  as brightly as the hands. The histogram is smoothed by a Gaussian of ``smoothing`` bins
  so hands, a little redder or darker than the face, still match.
"""

from __future__ import annotations

import cv2
import numpy as np

BINS = 35
RANGE = (96.0, 176.0)  # 8-bit Lab a and b levels histogrammed (128 = neutral)


class SkinModel:
    """A skin colour histogram learnt from face boxes, back-projected on Lab images.

    Parameters
    ----------
    bins : int
        Bins per channel (a and b).
    learning_rate : float
        Weight of a new face sample: ``H = (1 - rate) H + rate H_new``.
    smoothing : float
        Standard deviation (bins) of the Gaussian applied to the histogram ratio.
    """

    def __init__(self, bins: int = BINS, learning_rate: float = 0.05, smoothing: float = 0.7):
        if not 0.0 < learning_rate <= 1.0:
            raise ValueError(f"learning_rate must be in (0, 1], got {learning_rate}")
        self.bins = int(bins)
        self.learning_rate = float(learning_rate)
        self.smoothing = float(smoothing)
        self.skin_hist_: np.ndarray | None = None
        self.frame_hist_: np.ndarray | None = None
        self._lookup: np.ndarray | None = None

    @property
    def learnt(self) -> bool:
        return self.skin_hist_ is not None

    def _hist(self, lab: np.ndarray) -> np.ndarray:
        ranges = [RANGE[0], RANGE[1], RANGE[0], RANGE[1]]
        hist = cv2.calcHist([lab], [1, 2], None, [self.bins, self.bins], ranges)
        total = float(hist.sum())
        return hist / total if total > 0 else hist

    def update(self, lab: np.ndarray, face_box: np.ndarray) -> bool:
        """Learn from the central half of ``face_box`` ``(x, y, w, h)`` in the Lab image.

        Returns False (and learns nothing) when the box's centre is outside the image.
        """
        x, y, w, h = (float(c) for c in face_box)
        height, width = lab.shape[:2]
        x0, y0 = round(x + w / 4), round(y + h / 4)
        x1, y1 = round(x + 3 * w / 4), round(y + 3 * h / 4)
        x0, y0, x1, y1 = max(x0, 0), max(y0, 0), min(x1, width), min(y1, height)
        if x1 - x0 < 2 or y1 - y0 < 2:
            return False
        face = self._hist(lab[y0:y1, x0:x1])
        if face.sum() == 0:  # a face whose colours are all outside the range: not skin
            return False
        frame = self._hist(lab)
        rate = self.learning_rate
        if self.skin_hist_ is None or self.frame_hist_ is None:
            self.skin_hist_, self.frame_hist_ = face, frame
        else:
            self.skin_hist_ = (1 - rate) * self.skin_hist_ + rate * face
            self.frame_hist_ = (1 - rate) * self.frame_hist_ + rate * frame
        self._lookup = None
        return True

    def lookup(self) -> np.ndarray:
        """The back-projection table ``(bins, bins)`` float32, 0..255 (P(skin | a, b) scaled)."""
        if self.skin_hist_ is None or self.frame_hist_ is None:
            raise RuntimeError("the skin model has not seen a face yet")
        if self._lookup is None:
            # A colour seen less often in the frame than on the face is as skin-like as any.
            ratio = self.skin_hist_ / np.maximum(self.frame_hist_, self.skin_hist_ + 1e-9)
            ratio = ratio.astype(np.float32)
            if self.smoothing > 0:
                ratio = cv2.GaussianBlur(ratio, (0, 0), self.smoothing)
            peak = float(ratio.max())
            self._lookup = (ratio * (255.0 / peak)).astype(np.float32) if peak > 0 else ratio
        return self._lookup

    def back_project(self, lab: np.ndarray) -> np.ndarray:
        """Skin likelihood per pixel of the Lab image, uint8 0..255."""
        ranges = [RANGE[0], RANGE[1], RANGE[0], RANGE[1]]
        return cv2.calcBackProject([lab], [1, 2], self.lookup(), ranges, 1)
