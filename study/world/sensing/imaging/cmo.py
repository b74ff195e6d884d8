"""Close-minus-open (CMO) morphological pre-filter: keeps features smaller than the structuring element.

``CMO(I) = close(I) - open(I)``: closing fills dark features smaller than the element, opening removes bright ones,
so the difference is large on small dark or bright blobs (an aircraft at range) and near zero on the smooth sky and
on straight cloud edges, which survive both operations. This is the pre-filter of the CMO-HMM detector family
(Carnie, Walker, Corke, ICRA 2006; Lai, Mejias, Ford, J. Field Robotics 28(2), 2011), used by the paper. The element
is a 5 x 5 square here: features up to about 4 px wide pass, a design choice for the middle/long-range regime.

The output is normalized to a per-frame noise score ``z = (CMO - median) / (1.4826 MAD)`` (robust to the target
and to sparse clutter), so one threshold serves a quiet blue sky and a noisier, textured cloud scene.
"""

from __future__ import annotations

import cv2
import numpy as np

STRUCTURING_ELEMENT_PX = 5
_MAD_TO_SIGMA = 1.4826  # MAD of a unit normal


def cmo(image: np.ndarray, element_px: int = STRUCTURING_ELEMENT_PX) -> np.ndarray:
    """Close-minus-open of a float32 image (square element, edges replicated)."""
    kernel = cv2.getStructuringElement(cv2.MORPH_RECT, (element_px, element_px))
    closed = cv2.morphologyEx(image, cv2.MORPH_CLOSE, kernel, borderType=cv2.BORDER_REPLICATE)
    opened = cv2.morphologyEx(image, cv2.MORPH_OPEN, kernel, borderType=cv2.BORDER_REPLICATE)
    return closed - opened


def noise_score(response: np.ndarray, stride: int = 3) -> np.ndarray:
    """Normalize a CMO response to a robust noise score (median and MAD from every ``stride``-th pixel)."""
    sample = np.ascontiguousarray(response[::stride, ::stride], dtype=np.float32).ravel()
    median = _median(sample)
    np.abs(sample - np.float32(median), out=sample)
    sigma = max(_MAD_TO_SIGMA * _median(sample), 1e-3)
    return cv2.addWeighted(response, 1.0 / sigma, response, 0.0, -median / sigma)


def _median(values: np.ndarray) -> float:
    """np.median of a flat float32 array (partition in place: the array is reordered)."""
    n = len(values)
    half = n // 2
    if n % 2:
        values.partition(half)
        return float(values[half])
    values.partition((half - 1, half))
    return 0.5 * (float(values[half - 1]) + float(values[half]))


def cmo_score(image: np.ndarray, element_px: int = STRUCTURING_ELEMENT_PX) -> np.ndarray:
    """CMO then noise normalization: the detector's per-pixel measurement."""
    return noise_score(cmo(image, element_px))


def detect_cmo(image: np.ndarray, threshold: float, element_px: int = STRUCTURING_ELEMENT_PX):
    """Single-frame CMO detection: the strongest pixel (u, v) if its score reaches ``threshold``, else None."""
    score = cmo_score(image, element_px)
    _, peak, _, (u, v) = cv2.minMaxLoc(score)
    return ((float(u) + 0.5, float(v) + 0.5), float(peak)) if peak >= threshold else (None, float(peak))
