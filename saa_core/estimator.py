"""Bearing tracker: a Kalman filter on the intruder's azimuth and elevation, with own rotation as a known input.

State ``x = [az, el, u_az, u_el]``: the bearing and the part of its rate *not* caused by the host's rotation,
``u = q_dot - L_w(q) omega``. Prediction over ``dt``: ``q += (u + L_w(q) omega) dt``, ``u`` constant (white-noise
acceleration). Why not a plain constant-velocity model in ``q``: when the host starts an avoidance turn, the
bearings jump to a new rate of ~0.2-0.35 rad/s within one frame; a constant-velocity filter lags that step by
several frames (and may gate the true detections out), whereas the gyro-measured ``omega`` explains it exactly.
What remains in ``u`` -- translation and the intruder's own motion -- varies slowly at the ranges of interest.

Outputs, every frame once a track exists:
    q           filtered bearing
    q_dot       ``u + L_w(q) omega``, the full bearing rate (what the envelope's half-ellipse aligns with)
    de_dt       ``u - L_v(q) v / d_min``: the bearing motion not explained by the host's modelled motion, which
                is the paper's estimate of de/dt (eqs. 10-12). It absorbs the (1/d - 1/d_min) L_v v error of
                eq. 13, but at the intruder's bearing ``q``, while eq. 10's C_v is taken at the feature ``q_n``;
                so an exact estimate does *not* make the residue of eq. 12 vanish. In the horizontal plane it
                leaves ``rho = (L_v(q) - L_v(q_n)) v / d_min + (L_w(q) - L_w(q_n)) omega``, independent of the
                true range (0.04-0.09 rad/s in a head-on avoidance, as large as lambda1 e;
                ``tests/test_residual_rho.py``). Given a true ``range_m`` (stress-test oracle), ``d_min`` is
                replaced by it: for a static point de_dt -> 0.

Robustness: ``None`` (missed detection) predicts only; a NaN, an out-of-view bearing, or a detection outside the
Mahalanobis gate is dropped and counted, then treated as a miss. Outputs are always finite once a track exists.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from filterpy.kalman import predict as kf_predict
from filterpy.kalman import update as kf_update

from saa_core.controllers import design_range_m
from saa_core.conventions import wrap_pi
from saa_core.kinematics import MAX_ABS_ELEVATION_RAD, l_v_times, l_w_times, trig
from saa_core.params import SAAParams
from saa_core.types import Bearing, OwnState, floats

_H = np.array([[1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0]])
_H.flags.writeable = False
# Frame intervals t_k - t_{k-1} of k * dt frame times take about a dozen distinct values (the last bits differ);
# the transition matrices are kept per exact interval, and the cache is bounded for irregular callers.
_MAX_CACHED_STEPS = 64


def _clip_elevation(el_rad: float) -> float:
    return min(max(el_rad, -MAX_ABS_ELEVATION_RAD), MAX_ABS_ELEVATION_RAD)


def transition_matrices(dt_s: float, accel_sigma_rad_s2: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(F, B, Q)`` of the filter over ``dt_s``: constant ``u``, input ``L_w omega`` integrated into ``q``, and
    discrete white-noise acceleration on ``u`` per axis, ``[[dt^4/4, dt^3/2], [dt^3/2, dt^2]] sigma^2``."""
    f = np.eye(4)
    f[0, 2] = f[1, 3] = dt_s
    b = np.vstack([np.eye(2) * dt_s, np.zeros((2, 2))])
    s2 = accel_sigma_rad_s2**2
    q_pp, q_pv, q_vv = dt_s**4 / 4.0 * s2, dt_s**3 / 2.0 * s2, dt_s**2 * s2
    q = np.array([[q_pp, 0.0, q_pv, 0.0], [0.0, q_pp, 0.0, q_pv], [q_pv, 0.0, q_vv, 0.0], [0.0, q_pv, 0.0, q_vv]])
    for m in (f, b, q):
        m.flags.writeable = False
    return f, b, q


class BearingEstimate(NamedTuple):
    """One frame of a track, in floats (the per-frame loop reads them by name); ``q``, ``q_dot`` and ``de_dt`` give
    the pairs as arrays."""

    t_s: float
    azimuth_rad: float  # q, filtered
    elevation_rad: float
    azimuth_rate_rad_s: float  # q_dot = u + L_w(q) omega
    elevation_rate_rad_s: float
    de_dt_azimuth_rad_s: float  # de/dt = u - L_v(q) v / d
    de_dt_elevation_rad_s: float
    updated: bool  # a detection was accepted this frame
    consecutive_misses: int
    n_dropped: int  # NaN or out-of-view inputs, since the last reset
    n_gated: int  # detections rejected by the gate, since the last reset

    @property
    def q(self) -> np.ndarray:
        return np.array((self.azimuth_rad, self.elevation_rad))

    @property
    def q_dot(self) -> np.ndarray:
        return np.array((self.azimuth_rate_rad_s, self.elevation_rate_rad_s))

    @property
    def de_dt(self) -> np.ndarray:
        return np.array((self.de_dt_azimuth_rad_s, self.de_dt_elevation_rad_s))


class BearingEstimator:
    """One intruder track. ``in_view(az, el) -> bool`` (e.g. ``PinholeCamera.in_view``) rejects impossible inputs.

    The filter is filterpy's (``filterpy.kalman.predict`` and ``update``, the functional forms of ``KalmanFilter``'s
    methods, with the same arithmetic and none of the object's per-call copies); ``F``, ``B``, ``Q`` are built once
    per frame interval.
    """

    def __init__(self, params: SAAParams, in_view=None) -> None:
        self.params = params
        self.in_view = in_view
        self._r = np.eye(2) * params.bearing_sigma_rad**2
        self._r.flags.writeable = False
        self._r_var = float(self._r[0, 0])  # the gate's arithmetic in Python floats (the same IEEE operations)
        self._p0 = np.diag([params.bearing_sigma_rad**2] * 2 + [params.initial_rate_sigma_rad_s**2] * 2)
        self._p0.flags.writeable = False
        self._steps: dict[float, tuple[np.ndarray, np.ndarray, np.ndarray]] = {}
        self.reset()

    def reset(self) -> None:
        self._x: np.ndarray | None = None  # [az, el, u_az, u_el]
        self._xs: list[float] = []  # the same as Python floats (filterpy's inputs stay arrays)
        self._p: np.ndarray | None = None
        self._t_s = math.nan
        self.consecutive_misses = 0
        self.n_dropped = 0
        self.n_gated = 0

    @property
    def tracking(self) -> bool:
        return self._x is not None

    def _valid(self, bearing: Bearing) -> bool:
        az, el = bearing.azimuth_rad, bearing.elevation_rad
        if not (math.isfinite(az) and math.isfinite(el) and math.isfinite(bearing.t_s)):
            return False
        return self.in_view is None or bool(self.in_view(az, el))

    def _start(self, t_s: float, bearing: Bearing) -> None:
        self._x = np.array([bearing.azimuth_rad, bearing.elevation_rad, 0.0, 0.0])
        self._xs = self._x.tolist()
        self._p = self._p0.copy()
        self._t_s = t_s

    def _matrices(self, dt_s: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        fbq = self._steps.get(dt_s)
        if fbq is None:
            if len(self._steps) >= _MAX_CACHED_STEPS:
                self._steps.clear()
            fbq = self._steps[dt_s] = transition_matrices(dt_s, self.params.bearing_accel_sigma_rad_s2)
        return fbq

    def _predict(self, dt_s: float, q_rate: float, r_rate: float) -> None:
        xs = self._xs
        f, b, q = self._matrices(dt_s)
        u = l_w_times(*trig(xs[0], _clip_elevation(xs[1])), q_rate, r_rate)
        x, self._p = kf_predict(self._x, self._p, F=f, Q=q, u=np.array(u), B=b)
        xs = x.tolist()
        x[0] = xs[0] = wrap_pi(xs[0])
        self._x, self._xs = x, xs

    def step(
        self, t_s: float, bearing: Bearing | None, own: OwnState, range_m: float | None = None
    ) -> BearingEstimate | None:
        """One frame at ``t_s``; ``None`` while no track exists and nothing valid was detected.

        ``range_m`` (the true range, a stress-test oracle) replaces ``d_min`` in this frame's ``de_dt``; ``None``
        keeps ``d_min``. The filter itself does not use it.
        """
        if not math.isfinite(t_s):
            raise ValueError(f"t_s must be finite, got {t_s!r}")
        d_m = self.params.d_min_m if range_m is None else design_range_m(self.params, range_m)
        _, q_rate, r_rate = floats(own.body_rates_rad_s)
        u, v, w = floats(own.velocity_body_m_s)
        if not math.isfinite(q_rate + r_rate + u + v + w):  # a NaN or inf anywhere survives the sum
            raise ValueError("own.body_rates_rad_s and own.velocity_body_m_s must be finite")
        valid = bearing is not None and self._valid(bearing)
        if bearing is not None and not valid:
            self.n_dropped += 1
        if self._x is None:
            if not valid:
                return None
            self._start(t_s, bearing)
            return self._estimate(t_s, True, q_rate, r_rate, u, v, w, d_m)
        dt = t_s - self._t_s
        if dt < 0.0:
            raise ValueError(f"t_s must not go backwards (last {self._t_s}, got {t_s})")
        if dt > 0.0:
            self._predict(dt, q_rate, r_rate)
        self._t_s = t_s
        updated = valid and self._update(bearing)
        self.consecutive_misses = 0 if updated else self.consecutive_misses + 1
        return self._estimate(t_s, updated, q_rate, r_rate, u, v, w, d_m)

    def _update(self, bearing: Bearing) -> bool:
        """The measurement update with a valid detection; False (and counted) if the gate rejects it."""
        x0, x1 = self._xs[0], self._xs[1]
        y0 = wrap_pi(bearing.azimuth_rad - x0)
        y1 = bearing.elevation_rad - x1
        # Squared Mahalanobis distance with S = H P H^T + R, the 2x2 inverse written out.
        p, r = self._p, self._r_var
        s00, s01, s11 = p.item(0, 0) + r, p.item(0, 1), p.item(1, 1) + r
        d2 = (s11 * y0 * y0 - 2.0 * s01 * y0 * y1 + s00 * y1 * y1) / (s00 * s11 - s01 * s01)
        if d2 > self.params.gate_chi2:
            self.n_gated += 1
            return False
        # Hand filterpy the wrapped measurement so its own residual z - Hx equals ours; as a column, the shape its
        # reshape_z turns z into (a (2,) z is made 2-D and transposed first: the same numbers).
        self._x, self._p = kf_update(self._x, p, np.array([[x0 + y0], [x1 + y1]]), self._r, _H)
        self._xs = self._x.tolist()
        return True

    def _estimate(
        self, t_s: float, updated: bool, q_rate: float, r_rate: float, u: float, v: float, w: float, d_m: float
    ) -> BearingEstimate:
        az, el, u_az, u_el = self._xs
        ca, sa, ce, se = trig(az, _clip_elevation(el))
        w0, w1 = l_w_times(ca, sa, ce, se, q_rate, r_rate)
        v0, v1 = l_v_times(ca, sa, ce, se, u, v, w)
        return BearingEstimate(
            t_s,
            az,
            el,
            u_az + w0,
            u_el + w1,
            u_az - v0 / d_m,
            u_el - v1 / d_m,
            updated,
            self.consecutive_misses,
            self.n_dropped,
            self.n_gated,
        )
