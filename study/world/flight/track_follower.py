"""A JSBSim general-aviation intruder that flies a time-stamped track (turns, climbs, speed changes) with its own
10 Hz Python autopilot on the control surfaces (JSBSim's bundled GA models carry none).

Reference: the track's position at time t, linear between samples (a 1 s MIT LL track is piecewise straight), and
the velocity of the segment t falls in. Guidance chases the reference point, not just the path, so the intruder is
where the track says *when* it says (the designed closest approach is a place and a time):

    v_des = v_ref + K_ALONG e_along + (K_CROSS e_cross + KI int e_cross)    horizontal, saturated
    course = atan2(v_des);  bank = atan(V chi_dot_ref / g) + K_BANK (course - chi), |bank| <= MAX_BANK
    climb  = h_dot_ref + K_ALT (h_ref - h)  ->  pitch = trim pitch + asin(climb / V)
    speed  = |v_des| inside the model's trim envelope  ->  throttle PI

Inner loops as ``study.world.flight.autopilot.SurfaceLineHold`` (bank -> aileron PD, pitch -> elevator PD), whose gains
are
the c172p's; the same loops fly the J3Cub, c182 and T-6 (measured errors in aircraft/README.md).
``select_model`` picks the model whose trim envelope covers the track's speeds (``GA_ENVELOPES``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from saa_core.conventions import clip, wrap_pi
from study.world.flight import properties as P
from study.world.flight.aircraft import JSBSimAircraft
from study.world.flight.geodesy import GeodeticOrigin
from study.world.flight.state import AircraftState
from study.world.flight.vehicle import AircraftInit

G_M_S2 = 9.80665
# the studies' origin (study/scenarios/*.toml): where the envelopes below were measured
SEA_LEVEL = GeodeticOrigin(lat_rad=math.radians(47.0), lon_rad=math.radians(8.0), height_m=0.0, terrain_height_m=0.0)

# Level-flight trim envelopes (m/s) of JSBSim 1.3.3's bundled GA models at 300 m over sea-level ground (ISA, the
# studies' origin), measured with
# JSBSimAircraft.reset (full trim) on a 2.5 m/s grid: first and last speed that trims with controls inside their range
# (scripts/measure_ga_intruders.py regenerates them; aircraft/README.md shows them). In order of preference.
GA_ENVELOPES: dict[str, tuple[float, float]] = {
    "c172p": (25.0, 67.5),
    "c182": (47.5, 67.5),
    "t6texan2": (47.5, 115.0),
    "J3Cub": (20.0, 45.0),  # last: 65 hp climbs too little for most tracks; only for the slowest ones
}
ENVELOPE_MARGIN_M_S = 2.0  # commanded speeds kept this far inside the envelope
# a model is chosen for a track only this far inside its envelope: near the bottom a turn stalls it, near the top a
# turn needs more power than it has
BOTTOM_MARGIN_M_S, TOP_MARGIN_M_S = 5.0, 10.0


def select_model(min_speed_m_s: float, max_speed_m_s: float) -> str:
    """The first model (in ``GA_ENVELOPES`` order) whose envelope covers [min, max] with the margins; else the one
    covering most of it."""

    def span(name):
        lo, hi = GA_ENVELOPES[name]
        return lo + BOTTOM_MARGIN_M_S, hi - TOP_MARGIN_M_S

    for name in GA_ENVELOPES:
        lo, hi = span(name)
        if lo <= min_speed_m_s and max_speed_m_s <= hi:
            return name

    def covered(name):
        lo, hi = span(name)
        return min(hi, max_speed_m_s) - max(lo, min_speed_m_s)

    return max(GA_ENVELOPES, key=covered)


@dataclass(frozen=True)
class TimedTrack:
    """Time-stamped positions (local NED, m) with strictly increasing times."""

    t_s: np.ndarray
    position_ned_m: np.ndarray  # (N, 3)

    def __post_init__(self):
        t = np.asarray(self.t_s, float)
        p = np.asarray(self.position_ned_m, float)
        if t.ndim != 1 or t.size < 2 or p.shape != (t.size, 3) or np.any(np.diff(t) <= 0):
            raise ValueError("a track needs >= 2 samples, increasing times and (N, 3) positions")
        if not (np.all(np.isfinite(t)) and np.all(np.isfinite(p))):
            raise ValueError("a track's times and positions must be finite")

    def _segment(self, t_s: float) -> int:
        return int(np.clip(np.searchsorted(self.t_s, t_s, side="right") - 1, 0, self.t_s.size - 2))

    def position(self, t_s: float) -> np.ndarray:
        k = self._segment(t_s)
        s = (t_s - self.t_s[k]) / (self.t_s[k + 1] - self.t_s[k])  # beyond either end: straight on
        return self.position_ned_m[k] + s * (self.position_ned_m[k + 1] - self.position_ned_m[k])

    def velocity(self, t_s: float) -> np.ndarray:
        k = self._segment(t_s)
        return (self.position_ned_m[k + 1] - self.position_ned_m[k]) / (self.t_s[k + 1] - self.t_s[k])

    def course_rate_rad_s(self, t_s: float) -> float:
        """Change of course between this segment and the next, per second (0 on the last one)."""
        k = self._segment(t_s)
        if k + 2 >= self.t_s.size:
            return 0.0
        a, b = self.velocity(self.t_s[k] + 1e-9), self.velocity(self.t_s[k + 1] + 1e-9)
        return wrap_pi(math.atan2(b[1], b[0]) - math.atan2(a[1], a[0])) / (self.t_s[k + 1] - self.t_s[k])

    def initial_condition(self, aircraft: str) -> AircraftInit:
        v = self.velocity(self.t_s[0])
        horiz = math.hypot(v[0], v[1])
        return AircraftInit(
            aircraft=aircraft,
            position_ned_m=tuple(float(x) for x in self.position_ned_m[0]),
            heading_rad=math.atan2(v[1], v[0]),
            flight_path_rad=math.atan2(-v[2], horiz),
            airspeed_m_s=float(np.linalg.norm(v)),
        )


class TrackFollower:
    """10 Hz outer loop of a surface-controlled GA model (``JSBSimAircraft.follow``) flying a ``TimedTrack``."""

    K_ALONG_1_S = 0.05
    K_CROSS_1_S = 0.15
    KI_CROSS_1_S2 = 0.01
    MAX_CROSS_INT_M_S = 300.0
    MAX_CORRECTION_M_S = 8.0
    K_BANK_PER_RAD = 2.0
    MAX_BANK_RAD = math.radians(35.0)
    K_AIL_PHI, K_AIL_P = 0.5, 0.1
    K_ALT_1_S = 0.2
    MAX_CLIMB_ANGLE_RAD = math.radians(12.0)
    K_ELEV_THETA, K_ELEV_Q = 1.5, 0.5
    KI_GAMMA_1_S = 0.5
    ALPHA_LIMIT_RAD = math.radians(12.0)  # below the c172p's ~16 deg stall, the models' lowest
    K_SLOW_RAD_PER_M_S = 0.02
    K_THR_PER_M_S, KI_THR_PER_M = 0.1, 0.005
    DT_S = 0.1

    def __init__(self, aircraft: JSBSimAircraft, track: TimedTrack, t0_s: float = 0.0):
        self.aircraft = aircraft
        self.track = track
        self.t0_s = t0_s  # track time at the aircraft's state time 0
        trim = aircraft.trim
        self.elevator_trim = trim.elevator_norm if trim else 0.0
        self.gamma_int_rad_s = 0.0
        self.cross_int_m_s = 0.0
        self.throttle_trim = trim.throttle_norm if trim else 0.6
        self.aileron_trim = trim.aileron_norm if trim else 0.0
        self.speed_int_m = 0.0
        self.envelope = GA_ENVELOPES.get(aircraft.model, (0.0, math.inf))
        self._segments: dict[int, tuple] = {}  # segment index -> its floats (_segment)

    def update(self, state: AircraftState) -> None:
        """One 10 Hz step: the three surface commands for ``state``. Scalar math on the track's cached segment (it
        runs every frame of every encounter-set run; 2-3 element arrays cost more than the arithmetic)."""
        t = state.t_s + self.t0_s
        (t_k, p_k, dp, v_ref, along_n, along_e), course_rate = self._segment(t)
        s = (t - t_k) / dp[3]
        p_ref = (p_k[0] + s * dp[0], p_k[1] + s * dp[1], p_k[2] + s * dp[2])
        pn, pe, pd = (float(c) for c in state.position_ned_m)
        vn, ve, vd = (float(c) for c in state.velocity_ned_m_s)
        err_n, err_e = p_ref[0] - pn, p_ref[1] - pe
        along = err_n * along_n + err_e * along_e
        cross = err_n * -along_e + err_e * along_n  # cross direction (-along_e, along_n)
        # along the track the speed loop is slow (throttle -> speed), so the position gain is lower and has no
        # integral (it would wind up into a limit cycle); across it, an integral takes out steady offsets
        self.cross_int_m_s = clip(
            self.cross_int_m_s + cross * self.DT_S, -self.MAX_CROSS_INT_M_S, self.MAX_CROSS_INT_M_S
        )
        k_along = self.K_ALONG_1_S * along
        k_cross = self.K_CROSS_1_S * cross + self.KI_CROSS_1_S2 * self.cross_int_m_s
        corr_n, corr_e = k_along * along_n - k_cross * along_e, k_along * along_e + k_cross * along_n
        n = math.sqrt(corr_n * corr_n + corr_e * corr_e)
        if n > self.MAX_CORRECTION_M_S:
            corr_n, corr_e = corr_n * (self.MAX_CORRECTION_M_S / n), corr_e * (self.MAX_CORRECTION_M_S / n)
        vd_n, vd_e = v_ref[0] + corr_n, v_ref[1] + corr_e
        course_cmd = math.atan2(vd_e, vd_n)
        course = math.atan2(ve, vn)
        speed = max(state.airspeed_m_s, 1.0)
        bank_ff = math.atan(speed * course_rate / G_M_S2)
        phi_c = clip(
            bank_ff + self.K_BANK_PER_RAD * wrap_pi(course_cmd - course), -self.MAX_BANK_RAD, self.MAX_BANK_RAD
        )
        pr, q = float(state.body_rates_rad_s[0]), float(state.body_rates_rad_s[1])
        aileron = self.aileron_trim + self.K_AIL_PHI * (phi_c - state.roll_rad) - self.K_AIL_P * pr
        climb_cmd = -v_ref[2] + self.K_ALT_1_S * (-p_ref[2] + pd)
        gamma_c = clip(
            math.asin(clip(climb_cmd / speed, -1.0, 1.0)), -self.MAX_CLIMB_ANGLE_RAD, self.MAX_CLIMB_ANGLE_RAD
        )
        # flight-path loop: pitch command = commanded flight path + the measured alpha, so the pitch error is the
        # flight-path error; its integral finds the elevator a new speed or a bank needs
        gamma = math.atan2(-vd, math.hypot(vn, ve))
        self.gamma_int_rad_s = clip(self.gamma_int_rad_s + (gamma_c - gamma) * self.DT_S, -0.5, 0.5)
        theta_err = gamma_c - gamma + self.KI_GAMMA_1_S * self.gamma_int_rad_s
        lo, hi = self.envelope
        if state.airspeed_m_s < lo:  # slow: give up climbing for speed
            theta_err = min(theta_err, -self.K_SLOW_RAD_PER_M_S * (lo - state.airspeed_m_s))
        if state.alpha_rad > self.ALPHA_LIMIT_RAD:  # stall protection overrides the path
            theta_err = min(theta_err, -(state.alpha_rad - self.ALPHA_LIMIT_RAD))
        elevator = self.elevator_trim - (self.K_ELEV_THETA * theta_err - self.K_ELEV_Q * q)
        speed_cmd = clip(
            math.hypot(vd_n, vd_e) / max(math.cos(gamma_c), 0.5), lo + ENVELOPE_MARGIN_M_S, hi - ENVELOPE_MARGIN_M_S
        )
        speed_err = speed_cmd - state.airspeed_m_s
        throttle = self.throttle_trim + self.K_THR_PER_M_S * speed_err + self.KI_THR_PER_M * self.speed_int_m
        if 0.0 < throttle < 1.0 or (throttle >= 1.0) != (speed_err > 0.0):  # no wind-up against a stop
            self.speed_int_m = clip(self.speed_int_m + speed_err * self.DT_S, -60.0, 60.0)
        io = self.aircraft.io
        io.write(P.AILERON_CMD, clip(aileron, -1.0, 1.0))
        io.write(P.ELEVATOR_CMD, clip(elevator, -1.0, 1.0))
        io.write(P.THROTTLE_CMD, clip(throttle, 0.0, 1.0))

    def _segment(self, t_s: float):
        """The track's segment at ``t_s`` as floats, ``((t_k, p_k, (dp, dt), v, along unit vector), course rate)``:
        the same segment and numbers as ``TimedTrack.position`` / ``velocity`` / ``course_rate_rad_s``, built once
        per segment."""
        trk = self.track
        k = trk._segment(t_s)
        seg = self._segments.get(k)
        if seg is None:
            p0, p1 = trk.position_ned_m[k].tolist(), trk.position_ned_m[k + 1].tolist()
            t0, t1 = float(trk.t_s[k]), float(trk.t_s[k + 1])
            dt = t1 - t0
            dp = (p1[0] - p0[0], p1[1] - p0[1], p1[2] - p0[2], dt)
            v = (dp[0] / dt, dp[1] / dt, dp[2] / dt)
            norm = max(math.sqrt(v[0] * v[0] + v[1] * v[1]), 1e-6)
            seg = self._segments[k] = ((t0, p0, dp, v, v[0] / norm, v[1] / norm), trk.course_rate_rad_s(t0))
        return seg


def fly_track(
    track: TimedTrack, model: str | None = None, dt_s: float = 0.1, aircraft: JSBSimAircraft | None = None
) -> tuple[np.ndarray, np.ndarray, str]:
    """Fly ``track`` from its start to its end; (t_s, position_ned_m (N, 3), model)."""
    if model is None:
        speeds = np.linalg.norm(np.diff(track.position_ned_m, axis=0), axis=1) / np.diff(track.t_s)
        model = select_model(float(speeds.min()), float(speeds.max()))
    ac = aircraft if aircraft is not None and aircraft.model == model else JSBSimAircraft(model, origin=SEA_LEVEL)
    init = track.initial_condition(model)
    lo, hi = GA_ENVELOPES.get(model, (0.0, math.inf))
    init = AircraftInit(
        init.aircraft,
        init.position_ned_m,
        init.heading_rad,
        0.0,
        float(np.clip(init.airspeed_m_s, lo + ENVELOPE_MARGIN_M_S, hi - ENVELOPE_MARGIN_M_S)),
    )
    state = ac.reset(init)
    ac.follow(TrackFollower(ac, track, t0_s=float(track.t_s[0])))
    n = int(round((track.t_s[-1] - track.t_s[0]) / dt_s))
    ts, ps = [state.t_s], [state.position_ned_m]
    for _ in range(n):
        state = ac.advance(dt_s)
        ts.append(state.t_s)
        ps.append(state.position_ned_m)
    return np.asarray(ts) + track.t_s[0], np.asarray(ps), model
