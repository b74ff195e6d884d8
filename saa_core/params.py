"""``SAAParams``: every tuning value of the onboard algorithm, validated once and immutable.

Table 1 of the paper, mapped onto the sign and unit convention of ``saa_core.controllers``:

    r0 = 0.1 rad, r_th = 0.35 rad, eps0 = 0.01 rad per SAA update, eps1 = 0.2 rad/s   (as printed)
    lambda1 = -0.015, lambda2 = -0.02 (printed)  ->  0.15 1/s and 0.2 1/s             (ours)

The printed gains are negative and dimensionless. We write the closed loop as ``e_dot = -lambda e`` with
``lambda > 0`` in 1/s, and read the printed magnitudes as per-update decrements at the 10 Hz SAA rate:
``lambda = 0.015 * 10 Hz = 0.15 1/s``. Reading them as 1/s (0.015, 0.02) is also possible; both readings are
compared in ``docs/paper-comparison.md`` (reasoning in ``saa_core.controllers`` and ``docs/paper-notes.md``).

Units as read (an asymmetry the paper does not state): Table 1's eps0 and gains are read per SAA update
(``eps0_rad`` stays per update; the gains are converted to 1/s), eps1 per second (a threshold on ``|q_dot|``,
rad/s). So eps0 = 0.01 rad per update is 0.1 rad/s at 10 Hz and scales with the frame rate; eps1 does not.

Use ``dataclasses.replace(params, field=value)`` (validated again) or ``SAAParams.from_mapping(dict)``.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass


def _fail(name: str, value, why: str) -> ValueError:
    return ValueError(f"{name} {why}, got {value!r}")


def _real(name: str, value) -> float:
    # bool is an int subclass; a True radius is a bug, not 1.0.
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise _fail(name, value, "must be a real number")
    x = float(value)
    if not math.isfinite(x):
        raise _fail(name, value, "must be finite")
    return x


AFTER_END = ("path", "eq17", "hold", "latched_off")  # what the host does once the SAA has ended


@dataclass(frozen=True)
class SAAParams:
    # Dynamic safety envelope (paper eqs. 1-2, Table 1).
    r0_rad: float = 0.1  # initial circle radius
    r_th_rad: float = 0.35  # radius above which an enclosed forward direction triggers avoidance
    eps0_rad: float = 0.01  # radius growth per SAA update (eq. 1), so 0.1 rad/s at 10 Hz
    eps1_rad_s: float = 0.2  # |q_dot| above which the half-ellipse S is added
    # Look-ahead of S, a = r (1 + alpha |q_dot|). 1 s: the ellipse stretches by the fraction of a radius the
    # bearing would move in one second, i.e. 10 SAA updates -- long enough to matter at |q_dot| ~ eps1, short
    # enough that a manoeuvre-induced q_dot (the host turning at ~0.3 rad/s) does not double the envelope.
    alpha_s: float = 1.0
    # Visual servoing (eqs. 9, 10, 17), our convention: e_dot = -lambda e, lambda > 0 in 1/s.
    lambda1_1_s: float = 0.15  # avoidance gain, Table 1's 0.015 per update at 10 Hz
    lambda2_1_s: float = 0.2  # returning gain, Table 1's 0.02 per update at 10 Hz
    d_min_m: float = 150.0  # worst-case range assumed in C_v (eq. 9)
    saa_rate_hz: float = 10.0  # one supervisor step per camera frame
    # Saturation of the commanded body rates: ~20 deg/s, a coordinated turn a small fixed wing at 20 m/s can fly
    # (yaw rate 0.35 rad/s needs a bank of atan(20 * 0.35 / 9.81) ~ 35 deg).
    pitch_rate_limit_rad_s: float = 0.35
    yaw_rate_limit_rad_s: float = 0.35
    # AVOID -> RETURN when the forward direction is within this of the envelope boundary (or outside it);
    # RETURN -> AVOID only when it is deeper inside than this: a band against frame-by-frame chatter.
    return_tolerance_rad: float = 0.02
    # Envelope growth (eps0 per update) is known onboard; feeding its rate forward keeps the servo error from
    # settling at growth/lambda1 (0.67 rad with Table 1). False follows the paper literally.
    compensate_envelope_growth: bool = True
    # Rotate a late detection (capture time before the frame time) into the current body frame with the attitude
    # history (saa_core.latency); False feeds stale bearings to the estimator as if they were current.
    compensate_latency: bool = True
    # Bearing estimator (saa_core.estimator).
    bearing_sigma_rad: float = 0.002  # measurement noise, ~1.3 px at fx ~ 672 px
    bearing_accel_sigma_rad_s2: float = 0.05  # white-noise acceleration of the unexplained bearing rate
    initial_rate_sigma_rad_s: float = 0.5  # prior on the bearing rate at the first detection
    gate_probability: float = 0.999  # Mahalanobis gate; chi-square with 2 dof
    max_missed_frames: int = 5  # consecutive frames without an accepted detection before the intruder is lost
    # Readings the paper leaves open after the SAA ends (intruder out of view, Remark 3); ``saa_core.readings``.
    # "path": the host's path follower takes over (the shipped reading until #14); "eq17": the returning law
    # (eq. 17) keeps flying towards P^d; "hold": hold the heading for ``hold_s``, then the path follower;
    # "latched_off": the SAA never acts again after its first end.
    after_end: str = "path"
    hold_s: float = 10.0  # heading hold after the SAA ends ("hold" only)
    # Distance of the return waypoint P^d (eqs. 15-17) ahead of the host's projection on its planned path.
    return_waypoint_m: float = 300.0

    def __post_init__(self) -> None:
        positive = (
            "r0_rad",
            "r_th_rad",
            "eps1_rad_s",
            "lambda1_1_s",
            "lambda2_1_s",
            "d_min_m",
            "saa_rate_hz",
            "pitch_rate_limit_rad_s",
            "yaw_rate_limit_rad_s",
            "bearing_sigma_rad",
            "initial_rate_sigma_rad_s",
            "return_waypoint_m",
        )
        non_negative = ("eps0_rad", "alpha_s", "return_tolerance_rad", "bearing_accel_sigma_rad_s2", "hold_s")
        for name in positive:
            x = _real(name, getattr(self, name))
            if x <= 0.0:
                raise _fail(name, x, "must be positive")
            object.__setattr__(self, name, x)
        for name in non_negative:
            x = _real(name, getattr(self, name))
            if x < 0.0:
                raise _fail(name, x, "must be non-negative")
            object.__setattr__(self, name, x)
        if self.r_th_rad < self.r0_rad:
            raise _fail("r_th_rad", self.r_th_rad, f"must be >= r0_rad ({self.r0_rad})")
        p = _real("gate_probability", self.gate_probability)
        if not 0.0 < p < 1.0:
            raise _fail("gate_probability", p, "must lie in (0, 1)")
        object.__setattr__(self, "gate_probability", p)
        m = self.max_missed_frames
        if isinstance(m, bool) or not isinstance(m, int) or m < 0:
            raise _fail("max_missed_frames", m, "must be a non-negative integer")
        if not isinstance(self.compensate_envelope_growth, bool):
            raise _fail("compensate_envelope_growth", self.compensate_envelope_growth, "must be a bool")
        if not isinstance(self.compensate_latency, bool):
            raise _fail("compensate_latency", self.compensate_latency, "must be a bool")
        if self.after_end not in AFTER_END:
            raise _fail("after_end", self.after_end, f"must be one of {', '.join(AFTER_END)}")

    @property
    def dt_s(self) -> float:
        """Nominal SAA update interval."""
        return 1.0 / self.saa_rate_hz

    @property
    def gate_chi2(self) -> float:
        """Squared-Mahalanobis threshold: the chi-square(2) quantile, which has the closed form -2 ln(1 - p)."""
        return -2.0 * math.log(1.0 - self.gate_probability)

    @classmethod
    def from_mapping(cls, values: Mapping) -> SAAParams:
        """Build from a dict (e.g. a TOML table); unknown keys are rejected by name, missing keys keep defaults."""
        known = {f.name for f in dataclasses.fields(cls)}
        for key in values:
            if key not in known:
                raise ValueError(f"unknown SAA parameter {key!r}; known: {', '.join(sorted(known))}")
        return cls(**dict(values))

    def replace(self, **changes) -> SAAParams:
        """A validated copy with some fields changed."""
        return dataclasses.replace(self, **changes)
