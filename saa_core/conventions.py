"""The project's one conventions page: frames, angles, signs, units.

Every module in ``saa_core``, ``study`` and ``reports`` keeps to what is written here. Where the paper
("Vision-Based UAV Collision Avoidance with 2D Dynamic Safety Envelope") differs, ``docs/paper-notes.md`` says so.

Units
    SI inside: metres, seconds, radians, kilograms. Names carry units (``range_m``, ``yaw_rate_rad_s``).
    JSBSim's feet, knots and degrees are converted once, in ``study.world.flight.properties``.

Local inertial frame ``n`` (NED)
    A flat local tangent plane at a geodetic origin (latitude, longitude, height above the WGS-84 ellipsoid):
    x north, y east, z down, in metres. The paper's inertial frame has Z up; we use NED because it pairs with the
    FRD body frame and with JSBSim's own local frame. Altitude above the origin is ``-z``; every plot shows
    altitude upwards.

Body frame ``b`` (FRD)
    Origin at the camera centre (the paper puts the camera at the body origin), x forward along the camera's
    optical axis, y right, z down.

Attitude
    Euler angles in the 3-2-1 (yaw-pitch-roll) sequence: ``yaw_rad`` (heading, from north, positive east),
    ``pitch_rad`` (nose up positive), ``roll_rad`` (right wing down positive). ``R_bn`` rotates NED components
    into body components, ``v_b = R_bn @ v_n``; ``R_nb = R_bn.T``. Rotation matrices are named by frame pair.

Body rates
    ``p, q, r`` (roll, pitch, yaw rate) about body x, y, z, rad/s. The paper's control input is
    ``omega = [omega_y, omega_z] = [q, r]``; roll rate is outside the controller (zero-roll assumption).

Bearings of a point ``p_b`` in the body frame (the only thing the camera measures)
    azimuth   ``phi   = atan2(y_b, x_b)``            positive to the right, in (-pi, pi]
    elevation ``theta = atan2(-z_b, hypot(x_b, y_b))`` positive up, in [-pi/2, pi/2]
    ``q = [phi, theta]``. The forward direction is ``q = [0, 0]``. The unit line of sight is
    ``[cos(theta) cos(phi), cos(theta) sin(phi), -sin(theta)]``.

Camera pixels (paper, Figure 2)
    Pinhole camera on the body x axis, image W x H pixels, origin at the top-left corner, ``u`` to the right,
    ``v`` down; principal point at the image centre. ``u = cx + fx * y_b / x_b``, ``v = cy + fy * z_b / x_b``
    with ``fx = (W / 2) / tan(hfov / 2)`` and ``fy = (H / 2) / tan(vfov / 2)``. The field of view is the image
    rectangle in front of the camera (``x_b > 0``, ``0 <= u <= W``, ``0 <= v <= H``); default 110 x 70 degrees.

Time
    ``t_s`` is simulation time in seconds from the start of an encounter.
"""

from __future__ import annotations

import math

import numpy as np

from saa_core.types import floats


def clip(x: float, lo: float, hi: float) -> float:
    """``x`` limited to [lo, hi]: ``float(np.clip(x, lo, hi))`` for a scalar (NaN stays NaN) at a tenth of the cost."""
    return hi if x > hi else lo if x < lo else x


def wrap_pi(angle_rad: float) -> float:
    """The angle wrapped to [-pi, pi) by floor modulo: the one wrap of every heading, course and bearing error."""
    return (angle_rad + math.pi) % (2.0 * math.pi) - math.pi


def remainder_pi(angle_rad: float) -> float:
    """The angle wrapped to (-pi, pi] by the exact IEEE remainder (the sampled encounter geometry's convention)."""
    a = math.remainder(angle_rad, 2 * math.pi)
    return math.pi if a == -math.pi else a


def body_from_ned_rows(roll_rad: float, pitch_rad: float, yaw_rad: float) -> tuple[tuple[float, float, float], ...]:
    """The three rows of ``R_bn`` (3-2-1 Euler angles) as floats: for rotating one vector without an array."""
    cr, sr = math.cos(roll_rad), math.sin(roll_rad)
    cp, sp = math.cos(pitch_rad), math.sin(pitch_rad)
    cy, sy = math.cos(yaw_rad), math.sin(yaw_rad)
    return (
        (cp * cy, cp * sy, -sp),
        (sr * sp * cy - cr * sy, sr * sp * sy + cr * cy, sr * cp),
        (cr * sp * cy + sr * sy, cr * sp * sy - sr * cy, cr * cp),
    )


def rotate(rows, x: float, y: float, z: float) -> tuple[float, float, float]:
    """``R @ (x, y, z)`` for a rotation given by its rows (``body_from_ned_rows``), floats."""
    (a, b, c), (d, e, f), (g, h, i) = rows
    return a * x + b * y + c * z, d * x + e * y + f * z, g * x + h * y + i * z


def rotate_transposed(rows, x: float, y: float, z: float) -> tuple[float, float, float]:
    """``R.T @ (x, y, z)`` for a rotation given by its rows: the inverse rotation."""
    (a, b, c), (d, e, f), (g, h, i) = rows
    return a * x + d * y + g * z, b * x + e * y + h * z, c * x + f * y + i * z


def body_xyz(own, target_position_ned_m) -> tuple[float, float, float]:
    """The target's position relative to ``own`` in ``own``'s body axes (m), floats: ``R_bn (p_target - p_own)``.

    ``own`` is anything with ``position_ned_m`` and the 3-2-1 ``roll_rad``, ``pitch_rad``, ``yaw_rad`` (an
    ``OwnState``, or the simulator's aircraft state): the camera's view of an intruder and its true bearing."""
    n_t, e_t, d_t = floats(target_position_ned_m)
    n_o, e_o, d_o = floats(own.position_ned_m)
    rows = body_from_ned_rows(own.roll_rad, own.pitch_rad, own.yaw_rad)
    return rotate(rows, n_t - n_o, e_t - e_o, d_t - d_o)


def rotation_body_from_ned(roll_rad: float, pitch_rad: float, yaw_rad: float) -> np.ndarray:
    """``R_bn`` for 3-2-1 Euler angles: ``v_b = R_bn @ v_n``."""
    return np.array(body_from_ned_rows(roll_rad, pitch_rad, yaw_rad))


def bearing_from_body_xyz(x: float, y: float, z: float) -> tuple[float, float]:
    """Azimuth and elevation (rad) of the body-frame point ``(x, y, z)``, floats."""
    return math.atan2(y, x), math.atan2(-z, math.hypot(x, y))


def bearing_from_body(p_b: np.ndarray) -> tuple[float, float]:
    """Azimuth and elevation (rad) of a body-frame point."""
    return bearing_from_body_xyz(float(p_b[0]), float(p_b[1]), float(p_b[2]))


def line_of_sight_xyz(azimuth_rad: float, elevation_rad: float) -> tuple[float, float, float]:
    """``line_of_sight_body`` as three floats."""
    ce = math.cos(elevation_rad)
    return ce * math.cos(azimuth_rad), ce * math.sin(azimuth_rad), -math.sin(elevation_rad)


def line_of_sight_body(azimuth_rad: float, elevation_rad: float) -> np.ndarray:
    """Unit body-frame vector pointing along the bearing ``(azimuth, elevation)``."""
    return np.array(line_of_sight_xyz(azimuth_rad, elevation_rad))
