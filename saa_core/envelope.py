"""The paper's 2-D dynamic safety envelope ``L`` in the bearing plane ``F`` (azimuth, elevation), rad.

Shape. ``O`` is the circle of radius ``r`` centred on the intruder's bearing ``q``. When the intruder moves fast
enough in ``F`` (``|q_dot| > eps_1``), ``S`` is added: the half-ellipse centred on ``q`` with semi-major axis
``a = r (1 + alpha |q_dot|)`` along ``q_dot`` and semi-minor axis ``b = r``, keeping the half that ``q_dot`` points
into. ``L = O`` or ``L = O u S``.

Why semi-axes. We read the paper's "lengths of the long axis a_i and the short axis b_i" (eq. 2) as semi-axes.
With ``b = r`` the half-ellipse then meets the circle exactly on the circle's diameter perpendicular to ``q_dot``:
both pass through the two points ``q +- r n`` (``n`` perpendicular to ``q_dot``) with the same tangent (along
``q_dot``) there. Since ``a >= b = r`` the circle lies inside the full ellipse, so on the forward side the
half-ellipse covers the circle, and ``L`` is one region with a C1 boundary: the rear semicircle followed by the
forward half-ellipse arc. Read as full axis lengths, S would be half as wide as O and would lie wholly inside O
unless ``alpha |q_dot| > 1`` -- adding nothing -- and beyond that stick out as a narrow lobe with corners.

Units of alpha. ``a = r (1 + alpha |q_dot|)`` with ``q_dot`` in rad/s needs ``alpha`` in seconds, so ``alpha`` is
a look-ahead time: S stretches ahead of O by the fraction ``alpha |q_dot|`` of ``r``, more for a faster-moving bearing.

Nearest boundary point. The paper computes the point ``q_n`` of the boundary of ``L`` nearest to the forward
direction ``[0, 0]`` "numerically". We compute it exactly: in the envelope's own axes (``s`` along ``q_dot``, ``t``
across) the candidates are the nearest point of the rear semicircle (a radial projection, or a junction point) and
the nearest point of the forward half-ellipse arc. For ``s >= 0`` the latter is the nearest point of the full
ellipse, which lies in the query's quadrant and is found by a bisection on the stationarity condition that cannot
miss (Eberly's method); for ``s < 0`` the squared distance grows monotonically along the forward arc away from the
junction, so the nearest forward point is the junction on the query's side.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np


def _positive(name: str, value: float, allow_zero: bool = False) -> float:
    x = float(value)
    if not math.isfinite(x) or x < 0.0 or (x == 0.0 and not allow_zero):
        bound = "non-negative" if allow_zero else "positive"
        raise ValueError(f"{name} must be {bound} and finite, got {value!r}")
    return x


def _ellipse_root(ratio_sq: float, z0: float, z1: float, g: float) -> float:
    """Root of ``(ratio_sq z0 / (s + ratio_sq))^2 + (z1 / (s + 1))^2 = 1`` by bisection to machine precision."""
    n0 = ratio_sq * z0
    s0 = z1 - 1.0
    s1 = 0.0 if g < 0.0 else math.hypot(n0, z1) - 1.0
    s = s0
    for _ in range(2200):  # each step halves the bracket; doubles run out long before this
        s = 0.5 * (s0 + s1)
        if s in (s0, s1):
            break
        value = (n0 / (s + ratio_sq)) ** 2 + (z1 / (s + 1.0)) ** 2 - 1.0
        if value > 0.0:
            s0 = s
        elif value < 0.0:
            s1 = s
        else:
            break
    return s


def _nearest_on_ellipse_first_quadrant(a: float, b: float, y0: float, y1: float) -> tuple[float, float]:
    """Nearest point of the ellipse ``x0^2/a^2 + x1^2/b^2 = 1`` (``a >= b > 0``) to ``(y0, y1)``, both >= 0."""
    if y1 > 0.0:
        if y0 > 0.0:
            z0, z1 = y0 / a, y1 / b
            g = z0 * z0 + z1 * z1 - 1.0
            if g == 0.0:
                return y0, y1
            ratio_sq = (a / b) ** 2
            s = _ellipse_root(ratio_sq, z0, z1, g)
            x0 = ratio_sq * y0 / (s + ratio_sq)
            if s + 1.0 < 1e-4:
                # y1 / (s + 1) has lost its digits (query hugging the major axis); the ellipse equation has not.
                return x0, b * math.sqrt(max(0.0, 1.0 - (x0 / a) ** 2))
            return x0, y1 / (s + 1.0)
        return 0.0, b
    # On the major axis: near the centre the nearest points leave the axis (they are symmetric; take t >= 0).
    numer0 = a * y0
    denom0 = a * a - b * b
    if numer0 < denom0:
        x0 = a * numer0 / denom0
        return x0, b * math.sqrt(max(0.0, 1.0 - (x0 / a) ** 2))
    return a, 0.0


class Location(NamedTuple):
    """Where a point lies relative to ``L``: the nearest point of its boundary, membership, distance (rad)."""

    nearest_azimuth_rad: float
    nearest_elevation_rad: float
    inside: bool  # the point is in L (a closed set)
    distance_rad: float  # from the point to the nearest boundary point

    @property
    def nearest_rad(self) -> np.ndarray:
        """The nearest boundary point as a (2,) array (for the forward direction: the paper's q_n)."""
        return np.array((self.nearest_azimuth_rad, self.nearest_elevation_rad))

    @property
    def signed_distance_rad(self) -> float:
        """Distance to the boundary, negative inside ``L``."""
        return -self.distance_rad if self.inside else self.distance_rad


def _pair(name: str, value) -> tuple[float, float]:
    """``value`` as two finite floats; a ValueError naming ``name`` otherwise."""
    try:
        x, y = value
        x, y = float(x), float(y)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a pair of floats, got {value!r}") from None
    if not math.isfinite(x + y):  # a NaN or inf in either survives the sum
        raise ValueError(f"{name} must be finite, got {value!r}")
    return x, y


class EnvelopeShape:
    """One snapshot of ``L`` (read only): circle ``O`` and, if ``ellipse_active``, the forward half-ellipse ``S``.

    The queries are ``locate`` (nearest boundary point, membership and distance of a point: what the supervisor
    asks of the forward direction every frame) and ``contains`` (membership only). The local axes and ``a`` are
    derived once, at construction.
    """

    __slots__ = ("_q0", "_q1", "_d0", "_d1", "radius_rad", "alpha_s", "ellipse_active", "_a", "_cos", "_sin")

    def __init__(
        self, centre_rad, radius_rad: float, q_dot_rad_s=(0.0, 0.0), alpha_s: float = 0.0, ellipse_active=False
    ):
        """``centre_rad``: the intruder bearing q = (azimuth, elevation); ``radius_rad``: r, also the semi-minor
        axis b of S; ``q_dot_rad_s``: the bearing rate; ``alpha_s``: the look-ahead time in
        ``a = r (1 + alpha |q_dot|)``; ``ellipse_active``: decided by the caller (``|q_dot| > eps_1``)."""
        self._q0, self._q1 = _pair("centre_rad", centre_rad)
        d0, d1 = self._d0, self._d1 = _pair("q_dot_rad_s", q_dot_rad_s)
        r = self.radius_rad = _positive("radius_rad", radius_rad)
        self.alpha_s = _positive("alpha_s", alpha_s, allow_zero=True)
        self.ellipse_active = bool(ellipse_active)
        self._a = r * (1.0 + self.alpha_s * math.hypot(d0, d1)) if self.ellipse_active else r
        # By angle rather than q_dot / |q_dot|, which is not a unit vector when |q_dot| is denormal.
        heading = math.atan2(d1, d0)
        self._cos, self._sin = math.cos(heading), math.sin(heading)

    @property
    def centre_rad(self) -> np.ndarray:
        """(2,) the intruder bearing q = [azimuth, elevation]."""
        return np.array((self._q0, self._q1))

    @property
    def q_dot_rad_s(self) -> np.ndarray:
        """(2,) the bearing rate the half-ellipse is aligned with."""
        return np.array((self._d0, self._d1))

    @property
    def semi_major_rad(self) -> float:
        """``a`` of S; equals ``r`` when S is inactive (then S adds nothing to O)."""
        return self._a

    @property
    def semi_minor_rad(self) -> float:
        return self.radius_rad

    @property
    def has_ellipse(self) -> bool:
        """True when S reaches beyond O (active, moving, positive look-ahead)."""
        return self._a > self.radius_rad

    @property
    def axes(self) -> np.ndarray:
        """Rows: unit vector along ``q_dot`` (or +azimuth if ``q_dot`` is zero), and its left-hand perpendicular."""
        c, s = self._cos, self._sin
        return np.array([[c, s], [-s, c]])

    def _local(self, x: float, y: float) -> tuple[float, float]:
        dx, dy = x - self._q0, y - self._q1
        c, s = self._cos, self._sin
        return c * dx + s * dy, -s * dx + c * dy

    def _contains_local(self, s: float, t: float) -> bool:
        r, a = self.radius_rad, self._a
        if s * s + t * t <= r * r:
            return True
        return a > r and s >= 0.0 and (s / a) ** 2 + (t / r) ** 2 <= 1.0

    def contains(self, point) -> bool:
        """Membership of ``L`` (closed set) of ``point`` = (azimuth, elevation)."""
        return self._contains_local(*self._local(*_pair("point", point)))

    def locate(self, point=(0.0, 0.0)) -> Location:
        """Nearest boundary point of ``L`` to ``point`` (default: the forward direction, giving q_n), whether ``L``
        contains ``point``, and their distance."""
        x, y = _pair("point", point)
        s, t = self._local(x, y)
        inside = self._contains_local(s, t)
        s, t = self._nearest_local(s, t)
        c, sn = self._cos, self._sin
        nx, ny = self._q0 + c * s - sn * t, self._q1 + sn * s + c * t
        return Location(nx, ny, inside, math.hypot(nx - x, ny - y))

    def _nearest_local(self, s: float, t: float) -> tuple[float, float]:
        r, a = self.radius_rad, self._a
        side = 1.0 if t >= 0.0 else -1.0
        rho = math.hypot(s, t)
        # Rear semicircle (the whole circle when S is absent).
        # Radial projection by angle: dividing by rho loses all precision when rho is denormal.
        angle = math.atan2(t, s) if rho > 0.0 else math.pi
        radial = (r * math.cos(angle), r * math.sin(angle))
        if not a > r:
            return radial
        if rho == 0.0 or s <= 0.0:
            rear = radial  # from q itself every nearest candidate is at distance r; the rear one is as good
        else:
            rear = (0.0, side * r)
        # Forward half-ellipse arc.
        if s >= 0.0:
            x0, x1 = _nearest_on_ellipse_first_quadrant(a, r, s, abs(t))
            forward = (x0, side * x1)
        else:
            forward = (0.0, side * r)
        if math.hypot(forward[0] - s, forward[1] - t) < math.hypot(rear[0] - s, rear[1] - t):
            return forward
        return rear

    def boundary_polyline(self, n: int = 200) -> np.ndarray:
        """``(n, 2)`` closed polyline (last point = first) along the boundary, for plotting."""
        if int(n) != n or n < 3:
            raise ValueError(f"n must be an integer >= 3, got {n!r}")
        psi = np.linspace(0.0, 2.0 * np.pi, int(n))
        forward = np.cos(psi) >= 0.0
        # The same angle parameter on both arcs meets at cos(psi) = 0, where both give (0, +-r).
        s = np.where(forward, self.semi_major_rad, self.radius_rad) * np.cos(psi)
        t = self.radius_rad * np.sin(psi)
        return self.centre_rad + np.stack([s, t], axis=1) @ self.axes


class DynamicEnvelope:
    """The envelope evolving over SAA updates: created on detection, grown each update, eliminated on loss.

    ``r0_rad`` initial radius; ``eps0_rad`` growth per update (eq. 1: ``r_{i+1} = r_i + eps0``); ``eps1_rad_s``
    threshold on ``|q_dot|`` above which S is active; ``alpha_s`` the look-ahead time in ``a = r (1 + alpha |q_dot|)``
    (seconds, because ``q_dot`` is in rad/s).
    """

    def __init__(self, r0_rad: float, eps0_rad: float, eps1_rad_s: float, alpha_s: float) -> None:
        self.r0_rad = _positive("r0_rad", r0_rad)
        self.eps0_rad = _positive("eps0_rad", eps0_rad, allow_zero=True)
        self.eps1_rad_s = _positive("eps1_rad_s", eps1_rad_s, allow_zero=True)
        self.alpha_s = _positive("alpha_s", alpha_s, allow_zero=True)
        self._shape: EnvelopeShape | None = None
        self._updates = 0

    def update(self, q, q_dot, grow: bool = True) -> EnvelopeShape:
        """One SAA step with the intruder bearing ``q`` (rad) and its rate ``q_dot`` (rad/s), pairs. The radius grows
        by eps0 unless ``grow`` is False (a variant that grows only on detections); the first update gives r0."""
        if self._shape is None:
            radius_rad = self.r0_rad
        else:
            radius_rad = self._shape.radius_rad + self.eps0_rad if grow else self._shape.radius_rad
        # a NaN speed is not above eps1; the shape then refuses the NaN itself (naming centre_rad or q_dot_rad_s)
        ellipse_active = math.hypot(*q_dot) > self.eps1_rad_s
        self._shape = EnvelopeShape(q, radius_rad, q_dot, self.alpha_s, ellipse_active)
        self._updates += 1
        return self._shape

    def eliminate(self) -> None:
        """The intruder left the field of view: drop the envelope; the next update starts again at ``r0``."""
        self._shape = None
        self._updates = 0

    @property
    def active(self) -> bool:
        return self._shape is not None

    @property
    def shape(self) -> EnvelopeShape | None:
        return self._shape

    @property
    def updates(self) -> int:
        """Updates since the envelope was (re)created; ``radius = r0 + (updates - 1) eps0``."""
        return self._updates
