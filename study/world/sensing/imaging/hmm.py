"""Track-before-detect temporal filter: a bank of hidden Markov model (HMM) filters over the CMO score image.

The hidden state is the target's pixel. Each filter of the bank assumes a different image motion (a 3 x 3 transition
patch: staying put, or drifting towards one of the four diagonal neighbours), as the CMO-HMM detectors do (Lai,
Mejias, Ford, J. Field Robotics 28(2), 2011: a bank of HMM filters with different transition models, a test
statistic smoothed over frames, detection when it crosses a threshold). Per frame and filter:

    predicted = (1 - eps) * A (*) alpha + eps / N          (motion, plus a small chance the target appears anywhere)
    c         = sum(predicted * LR(z))                    (the frame's likelihood ratio "target somewhere" vs "none")
    alpha     = predicted * LR(z) / c
    eta       = lam * eta + (1 - lam) * log(c)            (exponentially weighted test statistic)

with the per-pixel likelihood ratio of a target of design score ``mu`` in unit-normal noise,
``LR(z) = exp(mu z - mu^2 / 2)``. The detector declares when the largest ``eta`` of the bank reaches ``tau``; the
reported pixel is that filter's most probable state, refined by the centroid of the positive score around it.

Design numbers (``HMMDesign``): ``mu = 3``, ``lam = 0.8`` (an effective memory of 5 frames, 0.5 s at 10 Hz),
``eps = 1e-3``; ``tau`` set for the false-alarm budget (``docs/sensor.md``). ``acquisition_frames`` gives the designed
delay for a target that appears with a steady score.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np

Z_CLIP = 12.0  # scores above this are clipped before exp: LR stays finite in float32


def _patches() -> list[np.ndarray]:
    stay = np.array([[0.05, 0.1, 0.05], [0.1, 0.4, 0.1], [0.05, 0.1, 0.05]], np.float32)
    patches = [stay]
    for du, dv in ((1, 1), (1, -1), (-1, 1), (-1, -1)):
        p = np.full((3, 3), 0.04, np.float32)
        p[1, 1] = 0.3
        p[1 + dv, 1 + du] = 0.3
        p[1, 1 + du] += 0.05
        p[1 + dv, 1] += 0.05
        patches.append(p / p.sum())
    return patches


PATCHES = _patches()


@dataclass(frozen=True)
class HMMDesign:
    mu: float = 3.0  # design target score (CMO noise units)
    lam: float = 0.8  # forgetting factor of the test statistic
    eps: float = 1e-3  # per-frame probability that the target (re)appears anywhere
    tau: float = 2.0  # detection threshold on the test statistic

    def steady_increment(self, score: float) -> float:
        """log c once the stationary filter has locked onto a one-pixel target of steady ``score`` on a silent
        background (every other pixel scores 0): the locked mass predicted onto the target pixel is
        ``(1 - eps) * a0`` (``a0`` the patch centre), and every other pixel's LR is ``exp(-mu^2 / 2)``, negligible."""
        a0 = float(PATCHES[0][1, 1])
        return math.log((1.0 - self.eps) * a0) + self.mu * score - 0.5 * self.mu**2

    def acquisition_frames(self, score: float, n_pixels: int) -> int:
        """Designed acquisition delay (frames from the target's first frame to the first declaration) for a one-pixel
        target of steady ``score`` appearing on a silent background of ``n_pixels``: the first frame starts from the
        uniform prior (mixture eps / N over all pixels), the following ones are locked (``steady_increment``)."""
        lr_t = math.exp(self.mu * min(score, Z_CLIP) - 0.5 * self.mu**2)
        lr_0 = math.exp(-0.5 * self.mu**2)
        first = math.log((lr_t + (n_pixels - 1) * lr_0) / n_pixels)  # uniform prior: the first frame's c
        eta = (1.0 - self.lam) * first
        k = 1
        steady = self.steady_increment(min(score, Z_CLIP))
        while eta < self.tau:
            if steady <= 0.0 or k > 10_000:
                return -1  # never declared
            eta = self.lam * eta + (1.0 - self.lam) * steady
            k += 1
        return k


DEFAULT_DESIGN = HMMDesign()


class HMMFilterBank:
    """The bank over a fixed-size region; ``shift`` moves the region (windowed mode) and carries the state along.

    ``spread_px > 0`` replaces the bank by one filter whose motion model is a Gaussian diffusion of that sigma per
    update: for a search that updates every few frames, during which a target moves several pixels.
    """

    def __init__(self, shape: tuple[int, int], design: HMMDesign = DEFAULT_DESIGN, spread_px: float = 0.0) -> None:
        self.design = design
        self.shape = shape
        self.spread_px = spread_px
        n = shape[0] * shape[1]
        self._floor = np.float32(design.eps / n)
        n_filters = 1 if spread_px > 0.0 else len(PATCHES)
        self.alpha = [np.full(shape, 1.0 / n, np.float32) for _ in range(n_filters)]
        self.eta = np.zeros(n_filters)
        self._pred = np.empty(shape, np.float32)  # scratch for the prediction step
        self._kernels = [p * np.float32(1.0 - design.eps) for p in PATCHES]

    def reset(self) -> None:
        n = self.shape[0] * self.shape[1]
        for a in self.alpha:
            a.fill(1.0 / n)
        self.eta[:] = 0.0

    def shift(self, du: int, dv: int) -> None:
        """The region moved by (du, dv) px: state that leaves is dropped, new pixels get the appearance floor."""
        if du == 0 and dv == 0:
            return
        m = np.float32([[1, 0, -du], [0, 1, -dv]])
        h, w = self.shape
        for i, a in enumerate(self.alpha):
            moved = cv2.warpAffine(
                a, m, (w, h), flags=cv2.INTER_NEAREST, borderMode=cv2.BORDER_CONSTANT, borderValue=float(self._floor)
            )
            self.alpha[i] = moved / max(float(moved.sum()), 1e-30)

    def update(self, score: np.ndarray) -> tuple[float, int]:
        """One frame of scores; returns (largest test statistic, index of its filter).

        In-place OpenCV arithmetic (the bank runs on every pixel of every frame: it is most of the pipeline's cost)."""
        d = self.design
        lr = np.minimum(score, np.float32(Z_CLIP)).astype(np.float32, copy=False)
        lr = cv2.exp(cv2.addWeighted(lr, d.mu, lr, 0.0, -0.5 * d.mu**2))
        pred = self._pred
        for i in range(len(self.alpha)):
            # predicted = (1 - eps) A * alpha + eps / N, then times the likelihood ratio
            if self.spread_px > 0.0:
                cv2.GaussianBlur(self.alpha[i], (0, 0), sigmaX=self.spread_px, dst=pred, borderType=cv2.BORDER_CONSTANT)
                cv2.addWeighted(pred, 1.0 - d.eps, pred, 0.0, float(self._floor), dst=pred)
            else:
                cv2.filter2D(
                    self.alpha[i],
                    -1,
                    self._kernels[i],
                    dst=pred,
                    delta=float(self._floor),
                    borderType=cv2.BORDER_CONSTANT,
                )
            cv2.multiply(pred, lr, dst=self.alpha[i])
            c = cv2.sumElems(self.alpha[i])[0]
            if c > 0.0:
                cv2.multiply(self.alpha[i], 1.0 / c, dst=self.alpha[i])
            else:
                self.alpha[i].fill(1.0 / pred.size)
            self.eta[i] = d.lam * self.eta[i] + (1.0 - d.lam) * math.log(max(c, 1e-300))
        best = int(np.argmax(self.eta))
        return float(self.eta[best]), best

    def peak(self, index: int) -> tuple[int, int]:
        """Most probable pixel (column, row) of filter ``index``."""
        _, _, _, loc = cv2.minMaxLoc(self.alpha[index])
        return int(loc[0]), int(loc[1])
