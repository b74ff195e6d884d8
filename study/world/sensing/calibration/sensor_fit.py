"""Fit the statistical detector (``study.world.sensing.detector_model``) to per-frame records of a detector's output.

Records (``study.world.sensing.imaging.approach.FrameRecord``) come from the image pipeline or, for checking the fit,
from
the statistical model itself. Fits:

- detection: the logistic ``p(x)`` (``p50``, ``scale`` in ln x) and the Markov persistence ``rho``, jointly by
  maximum likelihood of each run's detection sequence (first frame ``p``, then ``p + rho (1 - p)`` after a detection
  and ``p (1 - rho)`` after a miss);
- false tracks: onsets (a false report after a frame without one) per frame, scaled to a full frame per hour; their
  mean duration and the spread of their image velocity; the onsets counted at a ladder of thresholds
  (``FalseAlarmMeasurement``) with exact Poisson intervals, and the lowest threshold within a budget;
- acquisition: frames from a target's appearance to its first report.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import minimize
from scipy.stats import chi2

from study.world.sensing.sensor_profile import FALSE_TRACK_RULES


@dataclass(frozen=True)
class DetectionFit:
    p50: float
    scale: float
    rho: float
    n_frames: int


# The approaches' frames step the signal by 1-3 % (5-10 m per frame at 150-2000 m): a logistic narrower than that is
# not resolved, and a few approaches whose first detections happen to order perfectly in signal would drive the
# maximum-likelihood scale to 0 (a step). The fitted scale is kept above this floor.
SCALE_FLOOR = 0.02


def fit_detection(x: np.ndarray, detected: np.ndarray, run: np.ndarray) -> DetectionFit:
    """Joint maximum-likelihood fit of (p50, scale, rho) to detection sequences (frames with x > 0)."""
    keep = x > 0.0
    lx, d, r = np.log(x[keep]), detected[keep].astype(float), run[keep]
    first = np.ones(len(d), bool)
    first[1:] = r[1:] != r[:-1]
    prev = np.zeros(len(d), bool)
    prev[1:] = d[:-1] > 0.5
    prev &= ~first

    def nll(theta):
        m, log_s, logit_rho = theta
        s = SCALE_FLOOR + math.exp(log_s)
        rho = 1.0 / (1.0 + math.exp(-logit_rho))
        p = 0.5 * (1.0 + np.tanh(0.5 * (lx - m) / s))  # logistic, overflow-free
        p_now = np.where(first, p, np.where(prev, p + rho * (1.0 - p), p * (1.0 - rho)))
        p_now = np.clip(p_now, 1e-12, 1.0 - 1e-12)
        return -float(np.sum(d * np.log(p_now) + (1.0 - d) * np.log1p(-p_now)))

    m0 = float(np.median(lx[d > 0.5])) if np.any(d > 0.5) else float(np.median(lx))
    best = None
    for rho0 in (-1.0, 1.0, 3.0):
        res = minimize(
            nll,
            np.array([m0, math.log(0.3), rho0]),
            method="Nelder-Mead",
            options={"xatol": 1e-5, "fatol": 1e-6, "maxiter": 4000},
        )
        if best is None or res.fun < best.fun:
            best = res
    m, log_s, logit_rho = best.x
    return DetectionFit(math.exp(m), SCALE_FLOOR + math.exp(log_s), 1.0 / (1.0 + math.exp(-logit_rho)), int(keep.sum()))


@dataclass(frozen=True)
class FalseTrackFit:
    per_hour: float  # onsets per full frame per hour
    n_tracks: int
    exposure_h: float  # full-frame hours watched
    mean_duration_s: float
    speed_px_s: float  # standard deviation of the image velocity per axis


def false_tracks(
    false: np.ndarray, u: np.ndarray, v: np.ndarray, run: np.ndarray, frame_period_s: float, area_fraction: float = 1.0
) -> FalseTrackFit:
    """Count false tracks (maximal runs of false reports within a run) on frames covering ``area_fraction`` of a
    full frame; the rate is per full frame per hour (false tracks scale with the area watched)."""
    starts, ends = _runs(false, run)
    exposure_h = len(false) * frame_period_s * area_fraction / 3600.0
    durations = (ends - starts) * frame_period_s
    speeds = []
    for a, b in zip(starts, ends, strict=True):
        if b - a >= 3:
            t = (b - 1 - a) * frame_period_s
            speeds += [(u[b - 1] - u[a]) / t, (v[b - 1] - v[a]) / t]
    return FalseTrackFit(
        per_hour=len(starts) / exposure_h if exposure_h > 0 else math.nan,
        n_tracks=len(starts),
        exposure_h=exposure_h,
        mean_duration_s=float(durations.mean()) if len(durations) else math.nan,
        speed_px_s=float(np.sqrt(np.mean(np.square(speeds)))) if speeds else 0.0,
    )


def _runs(flag: np.ndarray, run: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Start and end (exclusive) indices of maximal runs of True that do not cross a run boundary."""
    f = flag.astype(bool)
    boundary = np.ones(len(f), bool)
    boundary[1:] = run[1:] != run[:-1]
    prev = np.zeros(len(f), bool)
    prev[1:] = f[:-1]
    start = f & (~prev | boundary)
    nxt_boundary = np.ones(len(f), bool)
    nxt_boundary[:-1] = boundary[1:]
    nxt = np.zeros(len(f), bool)
    nxt[:-1] = f[1:]
    end = f & (~nxt | nxt_boundary)
    return np.flatnonzero(start), np.flatnonzero(end) + 1


def onset_counts(statistic: np.ndarray, run: np.ndarray, taus: np.ndarray) -> np.ndarray:
    """False-track onsets (maximal runs of frames at or above the threshold, within a run) at each threshold."""
    return np.array([len(_runs(statistic >= t, run)[0]) for t in taus], int)


def poisson_interval(count: int, exposure: float, confidence: float = 0.95) -> tuple[float, float]:
    """Exact (Garwood) two-sided interval of a Poisson rate from ``count`` events in ``exposure``; [0, 3.69 / E]
    for no event at 95 %."""
    alpha = 1.0 - confidence
    lo = 0.0 if count == 0 else float(chi2.ppf(0.5 * alpha, 2 * count)) / 2.0
    hi = float(chi2.ppf(1.0 - 0.5 * alpha, 2 * count + 2)) / 2.0
    return lo / exposure, hi / exposure


@dataclass(frozen=True)
class FalseAlarmMeasurement:
    """False-track onsets counted on target-free frames, at a ladder of thresholds; rates per full-frame hour."""

    frames: int  # target-free frames watched
    exposure_h: float  # full-frame hours they amount to (frames x period x watched area / full frame)
    taus: np.ndarray
    onsets: np.ndarray  # counted onsets at each threshold

    def rate(self, tau: float) -> tuple[float, int, float, float]:
        """(rate per hour, count, 95 % interval low, high) at the ladder threshold ``tau``."""
        k = int(self.onsets[int(np.argmin(np.abs(self.taus - tau)))])
        lo, hi = poisson_interval(k, self.exposure_h)
        return k / self.exposure_h, k, lo, hi

    def pooled(self, other: FalseAlarmMeasurement) -> FalseAlarmMeasurement:
        """Both counts as one: frames, exposure and the onsets at every rung add (independent skies of one ladder)."""
        if len(self.taus) != len(other.taus) or not np.array_equal(self.taus, other.taus):
            raise ValueError("false-track ladders differ: counts pool only at the same thresholds")
        return FalseAlarmMeasurement(
            self.frames + other.frames, self.exposure_h + other.exposure_h, self.taus, self.onsets + other.onsets
        )

    def threshold_for(self, budget_per_hour: float, rule: str = "point") -> float:
        """The lowest ladder threshold from which on every rate is within the budget (counts are not strictly
        monotone: a long track can split into two onsets at a higher threshold). ``rule`` says which rate:
        ``"point"`` the measured one (count / exposure), ``"upper"`` its exact 95 % upper bound, so that the budget
        is *demonstrated* (zero counted needs 3.69 / budget full-frame hours)."""
        if rule not in FALSE_TRACK_RULES:
            raise ValueError(f"false-track rule {rule!r}; allowed {', '.join(FALSE_TRACK_RULES)}")
        if rule == "point":
            rates = self.onsets / self.exposure_h
        else:
            rates = np.array([poisson_interval(int(k), self.exposure_h)[1] for k in self.onsets])
        bad = np.flatnonzero(~(rates <= budget_per_hour))
        first = 0 if len(bad) == 0 else int(bad[-1]) + 1
        if first >= len(self.taus):
            need = (
                ""
                if rule == "point"
                else (
                    f"; the 95 % bound needs at least {poisson_interval(0, 1.0)[1] / budget_per_hour:.2f} full-frame h "
                    "with no false track (pool more counts, or the point rule)"
                )
            )
            raise ValueError(
                f"no threshold up to {self.taus[-1]:g} keeps false tracks within {budget_per_hour:g} "
                f"per hour ({rule} rule; {self.onsets[-1]} onsets in {self.exposure_h:.3f} h{need})"
            )
        return float(self.taus[first])


def acquisition_frames(first_report_frame: np.ndarray) -> int:
    """Frames without a report before the first one (median over pop-in runs; frame index 0 = the first frame)."""
    return int(np.median(first_report_frame))
