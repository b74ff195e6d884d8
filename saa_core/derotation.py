"""Roll de-rotation: a detection and the own-ship state seen from a "level-wings" frame ``l``.

The paper assumes zero roll. A fixed wing turns by banking, and a body-fixed camera then sees the world rotated by
the bank angle. ``derotate_roll`` re-expresses one frame's inputs in the level frame ``l``: the body frame ``b``
rotated about its own x axis by ``-roll``, so that ``l`` has the body's pitch and yaw and zero roll. In the terms
of ``saa_core.conventions``: ``R_ln = rotation_body_from_ned(0, pitch, yaw)`` and

    R_lb = R_ln @ R_nb = R_x(roll).T = [[1, 0, 0], [0, cos(roll), -sin(roll)], [0, sin(roll), cos(roll)]]

(``R_x(roll)`` is the roll factor of the 3-2-1 ``R_bn``). The camera still has the body's field of view; only the
bearings and the own-ship vectors change frame.

What the outputs are
    bearing      ``bearing_from_body(R_lb @ line_of_sight_body(az, el))``; ``t_s`` unchanged.
    own          ``roll_rad = 0``; pitch, yaw, position and ``t_s`` unchanged;
                 ``velocity_body_m_s = R_lb @ v_b`` (equals ``R_ln @ v_n``);
                 ``body_rates_rad_s = [p_l, q_l, r_l]``, the angular velocity of the *level frame* relative to NED,
                 in level-frame components.

The rates. The level frame rotates relative to the body at the roll rate ``roll_dot`` about the common x axis, so
its angular velocity is ``omega_l = omega_b - roll_dot x_b``. Because ``x_l = x_b``, subtracting ``roll_dot x_b``
changes only the x component: the y and z components of ``omega_l`` are those of ``R_lb @ omega_b``,

    q_l = q cos(roll) - r sin(roll) = pitch_dot,       r_l = q sin(roll) + r cos(roll) = yaw_dot cos(pitch),

and its x component is ``p_l = p - roll_dot = -yaw_dot sin(pitch) = -r_l tan(pitch)`` (from the 3-2-1 kinematics
``roll_dot = p + (q sin(roll) + r cos(roll)) tan(pitch)``). So the body's roll rate ``p`` is *not* passed on: it
only spins the body against the level frame, which is exactly what the de-rotation removes. ``omega_l`` is what
moves a bearing measured in ``l``; the estimator explains bearing motion with ``omega = [q, r]`` of its
``OwnState``, and ``[q_l, r_l]`` are the correct level-frame values for that. ``p_l`` is zero in level flight
(pitch 0) and small otherwise; the interaction matrices ignore any roll rate (the paper's zero-roll-rate
assumption), so ``p_l`` is reported for completeness, not used. No derivative of a measured angle is needed.

Inputs must be finite: a NaN in any field used raises ``ValueError`` naming it. ``bearing`` may be ``None`` (a
frame without a detection), then only the own state is de-rotated. A NaN detection is an error here: callers that
pass possibly-invalid detections on to the estimator (which drops and counts them) should do so without
de-rotating them.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from saa_core.conventions import bearing_from_body_xyz, line_of_sight_xyz
from saa_core.types import Bearing, OwnState


def rotation_level_from_body(roll_rad: float) -> np.ndarray:
    """``R_lb``: body components into level-frame components, ``v_l = R_lb @ v_b``."""
    c, s = math.cos(roll_rad), math.sin(roll_rad)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def _finite_scalar(name: str, value) -> float:
    x = float(value)
    if not math.isfinite(x):
        raise ValueError(f"{name} must be finite, got {value!r}")
    return x


def _finite_vector(name: str, value) -> tuple[float, float, float]:
    try:
        x, y, z = (float(v) for v in value)
    except (TypeError, ValueError):
        x = y = z = math.nan
    if not math.isfinite(x + y + z):  # a NaN or inf anywhere survives the sum
        raise ValueError(f"{name} must be a finite (3,) vector, got {value!r}")
    return x, y, z


def derotate_roll(bearing: Bearing | None, own: OwnState) -> tuple[Bearing | None, OwnState]:
    """The detection and own state in the level-wings frame (see the module docstring for every field)."""
    roll = _finite_scalar("own.roll_rad", own.roll_rad)
    pitch = _finite_scalar("own.pitch_rad", own.pitch_rad)
    vx, vy, vz = _finite_vector("own.velocity_body_m_s", own.velocity_body_m_s)
    wx, wy, wz = _finite_vector("own.body_rates_rad_s", own.body_rates_rad_s)
    c, s = math.cos(roll), math.sin(roll)  # R_lb = [[1, 0, 0], [0, c, -s], [0, s, c]]
    level_bearing = None
    if bearing is not None:
        az = _finite_scalar("bearing.azimuth_rad", bearing.azimuth_rad)
        el = _finite_scalar("bearing.elevation_rad", bearing.elevation_rad)
        x, y, z = line_of_sight_xyz(az, el)
        az_l, el_l = bearing_from_body_xyz(x, c * y - s * z, s * y + c * z)
        level_bearing = Bearing(t_s=bearing.t_s, azimuth_rad=az_l, elevation_rad=el_l, size_rad=bearing.size_rad)
    r_l = s * wy + c * wz
    w_l = np.array((-r_l * math.tan(pitch), c * wy - s * wz, r_l))  # p_l = p - roll_dot: the level frame does not roll
    level_own = replace(
        own, roll_rad=0.0, velocity_body_m_s=np.array((vx, c * vy - s * vz, s * vy + c * vz)), body_rates_rad_s=w_l
    )
    return level_bearing, level_own


class LevelFrameView:
    """The body camera's field of view, asked with level-frame bearings.

    De-rotated bearings live in the level frame, but the image rectangle is fixed to the body: a level-frame
    bearing is in view iff, rotated back by the current roll (``R_bl = R_lb.T``), it falls inside the camera's
    image. Set ``roll_rad`` every frame before the avoidance logic runs; the logic then uses this object where it
    would use the camera's ``in_view``.
    """

    def __init__(self, camera) -> None:
        self.camera = camera
        self.roll_rad = 0.0

    def in_view(self, azimuth_rad: float, elevation_rad: float) -> bool:
        c, s = math.cos(self.roll_rad), math.sin(self.roll_rad)
        x, y, z = line_of_sight_xyz(azimuth_rad, elevation_rad)
        return bool(self.camera.in_view(*bearing_from_body_xyz(x, c * y + s * z, -s * y + c * z)))
