"""Interaction matrices: how own-ship motion moves a static point's bearing ``q = [azimuth, elevation]``.

For a static point at body position ``p_b`` (range ``d``), the own ship's velocity ``v_b = (u, v, w)`` and body
rates ``omega = (0, q, r)`` (zero roll rate, as in the paper) give ``p_b_dot = -v_b - omega x p_b``. Differentiating
the bearings of ``saa_core.conventions`` along this motion gives

    q_dot = L_v @ v_b / d + L_w @ [q, r]

    L_v = [[ sin(az) / cos(el),  -cos(az) / cos(el),  0       ],
           [ sin(el) cos(az),     sin(el) sin(az),    cos(el) ]]

    L_w = [[-sin(az) tan(el),  -1],
           [-cos(az),           0]]

Only ``el = +-pi/2`` is singular (azimuth is undefined straight up or down); head-on (``az = el = 0``) is regular,
with ``det(L_w) = -cos(az)``. The derivation and the comparison with the paper's eqs. 4, 7, 8 are in
``docs/interaction-matrices.md``.
"""

from __future__ import annotations

import math

import numpy as np

# Bearings are evaluated with the elevation clamped to this: keeps L_w finite if a prediction drifts to the zenith.
MAX_ABS_ELEVATION_RAD = math.radians(89.0)
# Below this cos(elevation) the azimuth row blows up; the point is (numerically) straight above or below.
_MIN_COS_ELEVATION = 1e-9


def interaction_matrices(azimuth_rad: float, elevation_rad: float) -> tuple[np.ndarray, np.ndarray]:
    """``(L_v, L_w)``, shapes (2, 3) and (2, 2), with ``q_dot = L_v @ v_b / d + L_w @ [q_rate, r_rate]``."""
    az = float(azimuth_rad)
    el = float(elevation_rad)
    if not math.isfinite(az):
        raise ValueError(f"azimuth_rad must be finite, got {azimuth_rad!r}")
    if not math.isfinite(el):
        raise ValueError(f"elevation_rad must be finite, got {elevation_rad!r}")
    tr = trig(az, el)
    if tr[2] < _MIN_COS_ELEVATION:
        raise ValueError(f"elevation_rad must lie strictly inside (-pi/2, pi/2), got {elevation_rad!r}")
    # The columns are the products below on unit vectors: the matrices are a view of the per-frame laws' formulas.
    l_v = np.array([l_v_times(*tr, *unit) for unit in ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))]).T
    l_w = np.array([l_w_times(*tr, *unit) for unit in ((1.0, 0.0), (0.0, 1.0))]).T
    return l_v, l_w


# The products themselves, for the per-frame laws: on 2- and 3-vectors the arithmetic costs less than building the
# matrices (numpy's small matmuls may differ from these in the last bits).


def trig(azimuth_rad: float, elevation_rad: float) -> tuple[float, float, float, float]:
    """``(cos az, sin az, cos el, sin el)``, the four numbers both matrices are made of (inputs not checked)."""
    return math.cos(azimuth_rad), math.sin(azimuth_rad), math.cos(elevation_rad), math.sin(elevation_rad)


def l_v_times(ca: float, sa: float, ce: float, se: float, u: float, v: float, w: float) -> tuple[float, float]:
    """``L_v @ [u, v, w]`` from ``trig``."""
    return sa / ce * u - ca / ce * v, se * ca * u + se * sa * v + ce * w


def l_w_times(ca: float, sa: float, ce: float, se: float, q_rate: float, r_rate: float) -> tuple[float, float]:
    """``L_w @ [q, r]`` from ``trig``."""
    return -sa * se / ce * q_rate - r_rate, -ca * q_rate


def l_w_solve(ca: float, sa: float, ce: float, se: float, b0: float, b1: float) -> tuple[float, float]:
    """``[q, r]`` with ``L_w @ [q, r] = [b0, b1]`` (``det L_w = -cos az``, which the caller keeps away from 0)."""
    q_rate = -b1 / ca
    return q_rate, -sa * se / ce * q_rate - b0


def line_of_sight_rate(
    azimuth_rad: float,
    elevation_rad: float,
    azimuth_rate_rad_s: float,
    elevation_rate_rad_s: float,
    q_rate_rad_s: float,
    r_rate_rad_s: float,
) -> tuple[float, float]:
    """``u = q_dot - L_w(q) [q, r]`` (rad/s, azimuth and elevation components): the bearing rate not caused by
    the host's own rotation; the elevation clamped to ``MAX_ABS_ELEVATION_RAD`` (inputs not checked)."""
    el = min(max(elevation_rad, -MAX_ABS_ELEVATION_RAD), MAX_ABS_ELEVATION_RAD)
    w0, w1 = l_w_times(*trig(azimuth_rad, el), q_rate_rad_s, r_rate_rad_s)
    return azimuth_rate_rad_s - w0, elevation_rate_rad_s - w1
