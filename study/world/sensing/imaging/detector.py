"""The CMO-HMM detector on a full frame or on a window that follows a predicted pixel.

``Detector.frame(image, origin_uv)`` takes one camera frame of the region it watches (a full frame at origin (0, 0),
or a window whose top-left pixel is ``origin_uv``) and returns the reported detection (full-image pixel coordinates,
pixel (i, j) covering [i, i + 1) x [j, j + 1)) or None. Moving the window carries the filters' state along, so a
track survives the window following the target.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from study.world.sensing.imaging.cmo import STRUCTURING_ELEMENT_PX, cmo_score
from study.world.sensing.imaging.hmm import DEFAULT_DESIGN, HMMDesign, HMMFilterBank

CENTROID_HALF_PX = 2  # the centroid is taken over a 5 x 5 patch of positive score around the filter's peak


@dataclass(frozen=True)
class ImageDetection:
    u_px: float
    v_px: float
    statistic: float  # the bank's test statistic when declared


def centroid(score: np.ndarray, col: int, row: int, half: int = CENTROID_HALF_PX) -> tuple[float, float]:
    """Score-weighted centroid (pixel-centre coordinates of ``score``) of the positive score around (col, row)."""
    h, w = score.shape
    r0, r1 = max(0, row - half), min(h, row + half + 1)
    c0, c1 = max(0, col - half), min(w, col + half + 1)
    patch = np.maximum(score[r0:r1, c0:c1], 0.0)
    total = float(patch.sum())
    if total <= 0.0:
        return col + 0.5, row + 0.5
    cols = np.arange(c0, c1) + 0.5
    rows = np.arange(r0, r1) + 0.5
    return float(patch.sum(axis=0) @ cols) / total, float(patch.sum(axis=1) @ rows) / total


class Detector:
    """CMO pre-filter plus HMM filter bank over a region of fixed shape (rows, cols)."""

    def __init__(
        self,
        shape: tuple[int, int],
        design: HMMDesign = DEFAULT_DESIGN,
        element_px: int = STRUCTURING_ELEMENT_PX,
        spread_px: float = 0.0,
    ) -> None:
        self.shape = shape
        self.design = design
        self.element_px = element_px
        self.bank = HMMFilterBank(shape, design, spread_px)
        self._origin: tuple[int, int] | None = None
        self.last: ImageDetection | None = None

    def reset(self) -> None:
        self.bank.reset()
        self._origin = None

    def frame(self, image: np.ndarray, origin_uv: tuple[int, int] = (0, 0)) -> ImageDetection | None:
        if image.shape != self.shape:
            raise ValueError(f"image shape {image.shape} must be the detector's {self.shape}")
        if self._origin is not None:
            self.bank.shift(origin_uv[0] - self._origin[0], origin_uv[1] - self._origin[1])
        self._origin = origin_uv
        score = cmo_score(image, self.element_px)
        statistic, best = self.bank.update(score)
        col, row = self.bank.peak(best)
        u, v = centroid(score, col, row)
        # The peak is kept whatever the statistic, so a calibration can re-threshold a recorded run.
        self.last = ImageDetection(u + origin_uv[0], v + origin_uv[1], statistic)
        return self.last if statistic >= self.design.tau else None
