"""The two visual servoing laws: avoidance (paper eq. 10) and returning (eqs. 15-17), with rate saturation.

Error model (eq. 6, interaction matrices of ``saa_core.kinematics`` evaluated at the feature ``e``):

    e_dot = L_v(e) v / d + L_w(e) omega + de/dt,        omega = [q, r] (pitch and yaw body rate)

Sign and unit convention. Design for ``e_dot = -lambda1 e`` with ``lambda1 > 0`` in 1/s:

    omega_1 = L_w^-1 (-lambda1 e - C_v - de/dt_hat),    C_v = L_v(e) v / d_min   (eq. 9)

Substituting into eq. 6 gives ``e_dot = -lambda1 e + rho`` with
``rho = (1/d - 1/d_min) L_v v + de/dt - de/dt_hat``, the paper's eq. 11-12 with its ``-lambda1 e``, so
``e(t) = e0 exp(-lambda1 t)`` when ``rho = 0`` and ``e -> rho / lambda1`` for a constant residue. The printed
paper drops that minus in eq. 14 (``e_dot = lambda1 e``, which with its negative Table 1 gains is the same
statement) and writes ``+ L_w^-1 de/dt_hat`` in eq. 10, which would double the intruder term instead of
cancelling it (eq. 11 has ``- de/dt_hat``); we follow eq. 11.

Units of the gains. Table 1 prints lambda1 = -0.015 and lambda2 = -0.02 with no unit. We read them per SAA
update at 10 Hz: ``lambda1 = 0.15 1/s`` (6.7 s time constant) and ``lambda2 = 0.2 1/s``, the defaults of
``SAAParams``. Read as 1/s they are not impossible: the residue rho (``saa_core.estimator``, about
``V (sin q - sin q_n) / d_min`` ~ 0.05 rad/s head-on) drives the feature towards the nose by itself, so with
0.015 1/s the forward direction still leaves the envelope (7.0 s against 6.1 s with 0.15 1/s, kinematic
head-on). Both readings are options (``docs/paper-comparison.md``).

Returning (eqs. 15-17). The return waypoint ``P^d`` (NED) goes to the body frame with ``R_bn`` (the paper's
eq. 15 calls R "from B to I" but must map I into B), its bearing is taken with ``conventions.bearing_from_body``
(eq. 16 prints ``P_1`` twice under the root and, in a z-down body frame, would give elevation the wrong sign), and
``omega_2 = L_w^-1 (-lambda2 q_d - L_v(q_d) v / d_c)``, eq. 17 with our positive lambda2.

Range oracle (a stress test, not the paper). ``range_m`` (the true intruder range, if a study hands it in) replaces
``d_min`` in ``C_v``; ``design_range_m`` is the one place that picks and validates the range, shared with the
estimator's de/dt. ``range_m=None`` is the paper's ``d_min`` and leaves every number unchanged.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from saa_core.conventions import bearing_from_body_xyz, body_from_ned_rows, rotate
from saa_core.kinematics import l_v_times, l_w_solve, trig
from saa_core.params import SAAParams

# det(L_w) = -cos(azimuth): the laws are evaluated with the feature's azimuth and elevation clamped to this, so a
# feature far off the nose (possible for q_n or a waypoint behind) gives a large, saturated but finite command.
_MAX_MATRIX_ANGLE_RAD = math.radians(80.0)


class RateCommand(NamedTuple):
    """Commanded body rates after saturation; ``saturated`` says whether a limit was hit."""

    pitch_rate_rad_s: float
    yaw_rate_rad_s: float
    saturated: bool


def _clamped_trig(az: float, el: float) -> tuple[float, float, float, float]:
    """``kinematics.trig`` at the feature clamped to ``_MAX_MATRIX_ANGLE_RAD`` per axis."""
    lim = _MAX_MATRIX_ANGLE_RAD
    return trig(min(max(az, -lim), lim), min(max(el, -lim), lim))


def saturate(pitch_rate_rad_s: float, yaw_rate_rad_s: float, params: SAAParams) -> RateCommand:
    """Clip each rate to its limit (per axis, as an autopilot's rate loops would)."""
    q_lim, r_lim = params.pitch_rate_limit_rad_s, params.yaw_rate_limit_rad_s
    q = float(min(max(pitch_rate_rad_s, -q_lim), q_lim))
    r = float(min(max(yaw_rate_rad_s, -r_lim), r_lim))
    return RateCommand(q, r, q != pitch_rate_rad_s or r != yaw_rate_rad_s)


def design_range_m(params: SAAParams, range_m: float | None = None) -> float:
    """The range ``d`` the laws assume: ``params.d_min_m`` (eq. 9, the paper) or a known ``range_m`` (the oracle).

    ``range_m`` must be a finite positive number of metres; anything else raises ``ValueError`` naming it.
    """
    if range_m is None:
        return params.d_min_m
    # bool is an int subclass and a str would convert: both are bugs in the caller, not ranges.
    real = isinstance(range_m, int | float | np.integer | np.floating) and not isinstance(range_m, bool)
    if not (real and math.isfinite(range_m) and range_m > 0.0):
        raise ValueError(f"range_m must be a positive finite number of metres or None, got {range_m!r}")
    return float(range_m)


def avoidance_omega(e, de_dt_hat, velocity_body_m_s, lambda1_1_s: float, d_m: float) -> tuple[float, float]:
    """``omega_1 = [q, r]`` of eq. 10 (our signs), unsaturated: ``L_w^-1 (-lambda1 e - L_v(e) v / d - de/dt_hat)``.

    ``e`` (rad) and ``de_dt_hat`` (rad/s) are pairs, ``velocity_body_m_s`` the triple (u, v, w); ``d_m`` the range the
    law assumes (``design_range_m``). Not checked: the caller (``Supervisor``) validates its inputs once."""
    e0, e1 = e
    de0, de1 = de_dt_hat
    tr = _clamped_trig(e0, e1)
    c0, c1 = l_v_times(*tr, *velocity_body_m_s)
    return l_w_solve(*tr, -lambda1_1_s * e0 - c0 / d_m - de0, -lambda1_1_s * e1 - c1 / d_m - de1)


def return_bearing(
    waypoint_ned_m, position_ned_m, roll_rad: float, pitch_rad: float, yaw_rad: float
) -> tuple[float, float, float]:
    """``(q_d azimuth, q_d elevation, d_c_m)``: the return waypoint's bearing (eqs. 15-16, our frames) and range,
    from 3-sequences and the 3-2-1 attitude (finite inputs not checked)."""
    n0, e0, d0 = waypoint_ned_m
    n1, e1, d1 = position_ned_m
    x, y, z = rotate(body_from_ned_rows(roll_rad, pitch_rad, yaw_rad), n0 - n1, e0 - e1, d0 - d1)
    d_c = math.sqrt(x * x + y * y + z * z)
    if d_c <= 0.0:
        raise ValueError("waypoint_ned_m coincides with position_ned_m; the return bearing is undefined")
    return (*bearing_from_body_xyz(x, y, z), d_c)


def returning_omega(q_d, d_c_m: float, velocity_body_m_s, lambda2_1_s: float) -> tuple[float, float]:
    """``omega_2 = [q, r]`` of eq. 17, before saturation: ``L_w^-1 (-lambda2 q_d - L_v(q_d) v / d_c)``; ``q_d`` a
    pair (rad), ``d_c_m`` > 0 known from navigation (not checked)."""
    q0, q1 = q_d
    tr = _clamped_trig(q0, q1)
    c0, c1 = l_v_times(*tr, *velocity_body_m_s)
    return l_w_solve(*tr, -lambda2_1_s * q0 - c0 / d_c_m, -lambda2_1_s * q1 - c1 / d_c_m)
