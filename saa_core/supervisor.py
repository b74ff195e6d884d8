"""The SAA state machine: one ``Supervisor.step`` per camera frame, bearings and own state in, body rates out.

Modes and transitions (the paper's rules, made exact where it is vague):

    IDLE     no track. A valid detection starts the estimator and the envelope -> MONITOR.
    MONITOR  the envelope grows (eq. 1). Forward direction [0, 0] inside L and r > r_th -> AVOID.
    AVOID    eq. 10 drives q_n onto the forward direction. When the forward direction is outside L, or within
             ``return_tolerance_rad`` of its boundary ("s reaches s*") -> RETURN.
    RETURN   eq. 17 points the nose at the return waypoint. The envelope keeps evolving (Remark 4): when the
             forward direction is inside L by more than the tolerance -> AVOID again. The band between the two
             thresholds stops a switch on every frame while the nose rides along the boundary.
    DONE     the intruder left the view: its predicted bearing is outside the camera's field of view, or more
             than ``max_missed_frames`` consecutive frames passed without an accepted detection. The envelope is
             eliminated and the track dropped; the next frame starts from IDLE (a new intruder).

From MONITOR, AVOID or RETURN the loss test runs first, so any of them can end in DONE. ``Command.active`` is True
in AVOID and RETURN only; then the aircraft flies ``Command``'s rates instead of its path following.

Envelope growth. eq. 1 grows the radius by eps0 every frame, which moves q_n away from the centre at
``eps0 * rate / r`` times ``q_n - q`` (exact for the circle, the proportions of O u S being kept). This rate is
known onboard; with ``compensate_envelope_growth`` it is added to the estimator's de/dt, otherwise the servo error
settles at ``growth / lambda1`` instead of converging.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass

import numpy as np

from saa_core.camera import PinholeCamera
from saa_core.controllers import avoidance_omega, design_range_m, return_bearing_xyz, returning_omega, saturated
from saa_core.envelope import DynamicEnvelope, EnvelopeShape
from saa_core.estimator import BearingEstimate, BearingEstimator
from saa_core.latency import AttitudeHistory
from saa_core.params import SAAParams
from saa_core.types import Bearing, OwnState, field_names, floats, frozen_record

_NAN2 = np.full(2, np.nan)
_NAN2.flags.writeable = False
# The radius is a running sum of eps0 steps; without this slack 0.1 + 25 * 0.01 = 0.35000000000000003 would count
# as "r > r_th = 0.35" one frame early.
_RADIUS_SLACK_RAD = 1e-9
_IDLE_RATES = (0.0, 0.0, False)  # MONITOR: no rates flown


class Mode(enum.Enum):
    IDLE = "IDLE"
    MONITOR = "MONITOR"
    AVOID = "AVOID"
    RETURN = "RETURN"
    DONE = "DONE"


@dataclass(frozen=True)
class Command:
    """Output of one SAA frame. Rates are finite always (0.0 when inactive); telemetry is NaN where undefined."""

    t_s: float
    mode: Mode
    active: bool  # fly these rates (AVOID, RETURN) instead of path following
    pitch_rate_rad_s: float
    yaw_rate_rad_s: float
    saturated: bool
    radius_rad: float
    a_rad: float
    b_rad: float
    ellipse_active: bool
    q: np.ndarray  # (2,) estimated intruder bearing
    q_dot: np.ndarray  # (2,) estimated bearing rate
    q_n: np.ndarray  # (2,) nearest envelope boundary point to the forward direction
    e: np.ndarray  # (2,) servo error q_n - s*, s* = [0, 0]
    de_dt_hat: np.ndarray  # (2,) de/dt fed to eq. 10 (estimator + envelope growth)
    q_d: np.ndarray  # (2,) bearing of the return waypoint (RETURN only)
    forward_in_envelope: bool
    consecutive_misses: int
    n_dropped: int  # NaN / out-of-view detections since the supervisor was created
    n_gated: int  # detections rejected by the Mahalanobis gate since the supervisor was created
    # A manoeuvre after the SAA ended (saa_core.readings: heading hold, eq. 17 continued): active, mode RETURN,
    # but not part of an avoidance (no envelope need exist); metrics leave it out of the avoidance intervals.
    returning_after_loss: bool = False
    # Looming (saa_core.looming; the looming variant only): time to contact (inf: not closing) and the predicted miss
    # in intruder sizes; NaN where the size is not resolved or the rule does not measure it.
    tau_s: float = math.nan
    miss_sizes: float = math.nan


_COMMAND_FIELDS = field_names(Command)
# A Command's values when nothing is flown, in field order: zero rates, NaN telemetry (t_s, mode and the counters
# are set per frame).
_INACTIVE = dict(
    t_s=math.nan,
    mode=None,
    active=False,
    pitch_rate_rad_s=0.0,
    yaw_rate_rad_s=0.0,
    saturated=False,
    radius_rad=math.nan,
    a_rad=math.nan,
    b_rad=math.nan,
    ellipse_active=False,
    q=_NAN2,
    q_dot=_NAN2,
    q_n=_NAN2,
    e=_NAN2,
    de_dt_hat=_NAN2,
    q_d=_NAN2,
    forward_in_envelope=False,
    consecutive_misses=0,
    n_dropped=0,
    n_gated=0,
    returning_after_loss=False,
    tau_s=math.nan,
    miss_sizes=math.nan,
)


def _finite_vector(name: str, value, n: int) -> tuple[float, ...]:
    """``value`` as ``n`` floats; a ValueError naming ``name`` if it has another length or a non-finite entry."""
    try:
        values = floats(value)
    except (TypeError, ValueError):
        values = ()
    if len(values) != n or not math.isfinite(sum(values)):  # a NaN or inf anywhere survives the sum
        raise ValueError(f"{name} must be a finite ({n},) vector, got {value!r}")
    return values


class IntruderTrack:
    """One intruder's bearing track and the rule that ends it, shared by every avoidance logic.

    ``update`` runs the ``BearingEstimator`` and the loss test of the module docstring (more than
    ``max_missed_frames`` misses, or a predicted bearing outside the camera's view on a frame without an accepted
    detection). ``command`` builds a ``Command`` with inactive defaults (zero rates, NaN telemetry) and the drop
    counters summed over every track since creation.
    """

    def __init__(self, params: SAAParams, camera: PinholeCamera) -> None:
        self.params = params
        self.camera = camera
        self.estimator = BearingEstimator(params, in_view=camera.in_view)
        self._history = AttitudeHistory() if params.compensate_latency else None
        self._dropped_before = 0
        self._gated_before = 0

    def update(
        self, t_s: float, bearing: Bearing | None, own: OwnState, range_m: float | None = None
    ) -> tuple[BearingEstimate | None, bool]:
        """``(estimate, lost)``: ``estimate`` is None while there is no track; ``lost`` means the track just ended
        (call ``drop`` after building this frame's command)."""
        est = self.estimator.step(t_s, self._to_now(bearing, own), own, range_m)
        if est is None:
            return None, False
        lost = est.consecutive_misses > self.params.max_missed_frames
        out_of_view = not est.updated and not self.camera.in_view(*est.q.tolist())
        return est, lost or out_of_view

    def advance(self, t_s: float, bearing: Bearing | None, own: OwnState, d_m: float):
        """``update`` on floats for a caller that has checked ``t_s`` and picked ``d_m``: ``(estimate, lost)`` with
        the estimate as ``BearingEstimator.advance``'s tuple (or None)."""
        out = self.estimator.advance(t_s, self._to_now(bearing, own), own, d_m)
        if out is None:
            return None, False
        if self.estimator.consecutive_misses > self.params.max_missed_frames:
            return out, True
        return out, not out[6] and not self.camera.in_view(out[0], out[1])

    def _to_now(self, bearing: Bearing | None, own: OwnState) -> Bearing | None:
        if self._history is not None and (bearing is None or math.isfinite(bearing.t_s)):
            return self._history.to_now(bearing, own)
        return bearing

    def drop(self) -> None:
        self._dropped_before += self.estimator.n_dropped
        self._gated_before += self.estimator.n_gated
        self.estimator.reset()

    def flying(self, t_s: float, mode: Mode, rates, **fields) -> Command:
        """A ``Command`` that flies ``rates`` (a ``controllers.RateCommand``): the logic is active."""
        return self.command(
            t_s,
            mode,
            active=True,
            pitch_rate_rad_s=rates.pitch_rate_rad_s,
            yaw_rate_rad_s=rates.yaw_rate_rad_s,
            saturated=rates.saturated,
            **fields,
        )

    def command(self, t_s: float, mode: Mode, **fields) -> Command:
        values = dict(_INACTIVE)
        values["t_s"] = t_s
        values["mode"] = mode
        values["consecutive_misses"] = self.estimator.consecutive_misses
        values["n_dropped"] = self._dropped_before + self.estimator.n_dropped
        values["n_gated"] = self._gated_before + self.estimator.n_gated
        if fields:
            if not fields.keys() <= _COMMAND_FIELDS:  # what Command(**values) would refuse
                raise TypeError(f"Command has no field(s) {sorted(fields.keys() - _COMMAND_FIELDS)}")
            values.update(fields)
        return frozen_record(Command, values)

    def tracked_command(
        self,
        t_s: float,
        mode: Mode,
        rates: tuple[float, float, bool],
        shape: EnvelopeShape,
        q: np.ndarray,
        q_dot: np.ndarray,
        q_n: np.ndarray,
        de_dt_hat: np.ndarray,
        q_d: np.ndarray,
        inside: bool,
    ) -> Command:
        """The envelope's ``Command`` of a frame with a track, every field written at once: what ``command`` /
        ``flying`` give with these fields (``rates`` = (pitch, yaw, saturated); active unless MONITOR; ``e`` is
        ``q_n``, s* being the forward direction)."""
        est = self.estimator
        return frozen_record(
            Command,
            {
                "t_s": t_s,
                "mode": mode,
                "active": mode is not Mode.MONITOR,
                "pitch_rate_rad_s": rates[0],
                "yaw_rate_rad_s": rates[1],
                "saturated": rates[2],
                "radius_rad": shape.radius_rad,
                "a_rad": shape.semi_major_rad,
                "b_rad": shape.semi_minor_rad,
                "ellipse_active": shape.ellipse_active,
                "q": q,
                "q_dot": q_dot,
                "q_n": q_n,
                "e": q_n,
                "de_dt_hat": de_dt_hat,
                "q_d": q_d,
                "forward_in_envelope": inside,
                "consecutive_misses": est.consecutive_misses,
                "n_dropped": self._dropped_before + est.n_dropped,
                "n_gated": self._gated_before + est.n_gated,
                "returning_after_loss": False,
                "tau_s": math.nan,
                "miss_sizes": math.nan,
            },
        )


def validate_step_inputs(
    t_s: float, waypoint_ned_m, range_m: float | None, params: SAAParams
) -> tuple[float, float, float]:
    """The checks every ``step`` makes before touching its state; returns the waypoint as three floats."""
    return _checked_inputs(t_s, waypoint_ned_m, range_m, params)[0]


def _checked_inputs(t_s: float, waypoint_ned_m, range_m: float | None, params: SAAParams):
    """``validate_step_inputs`` and the range the laws assume (``controllers.design_range_m``)."""
    if not math.isfinite(t_s):
        raise ValueError(f"t_s must be finite, got {t_s!r}")
    waypoint = _finite_vector("waypoint_ned_m", waypoint_ned_m, 3)
    return waypoint, params.d_min_m if range_m is None else design_range_m(params, range_m)


class Supervisor:
    def __init__(self, params: SAAParams, camera: PinholeCamera) -> None:
        self.params = params
        self.camera = camera
        self._track = IntruderTrack(params, camera)
        self._envelope = DynamicEnvelope(params.r0_rad, params.eps0_rad, params.eps1_rad_s, params.alpha_s)
        self._mode = Mode.IDLE

    @property
    def mode(self) -> Mode:
        return self._mode

    def _drop_track(self) -> None:
        self._track.drop()
        self._envelope.eliminate()

    def _command(self, t_s: float, mode: Mode, **fields) -> Command:
        return self._track.command(t_s, mode, **fields)

    def step(
        self, t_s: float, bearing: Bearing | None, own: OwnState, waypoint_ned_m, range_m: float | None = None
    ) -> Command:
        """One SAA frame at ``t_s`` with this frame's detection (or None) and the return waypoint P^d (NED, m).

        ``range_m``: the true intruder range (m), a stress-test oracle. Given, it replaces ``d_min`` in the
        avoidance law's C_v (eq. 9) and in the estimator's de/dt; ``None`` (default) is the paper's method.
        """
        p = self.params
        waypoint, d_m = _checked_inputs(t_s, waypoint_ned_m, range_m, p)
        if self._mode is Mode.DONE:
            self._mode = Mode.IDLE
        out, lost = self._track.advance(t_s, bearing, own, d_m)
        if out is None:
            self._mode = Mode.IDLE
            return self._track.command(t_s, Mode.IDLE)
        q0, q1, d0, d1, h0, h1, _ = out
        q, q_dot = np.array((q0, q1)), np.array((d0, d1))
        if lost:
            cmd = self._track.command(t_s, Mode.DONE, q=q, q_dot=q_dot)
            self._drop_track()
            self._mode = Mode.DONE
            return cmd

        shape = self._envelope.update_xy(q0, q1, d0, d1)
        # q_n (e = q_n - s*, s* = the forward direction [0, 0]) and whether s* is inside L
        n0, n1, inside = shape.nearest_and_contains_xy(0.0, 0.0)
        depth = math.hypot(n0, n1)
        tol = p.return_tolerance_rad
        mode = Mode.MONITOR if self._mode is Mode.IDLE else self._mode
        if mode is Mode.MONITOR and inside and shape.radius_rad > p.r_th_rad + _RADIUS_SLACK_RAD:
            mode = Mode.AVOID
        elif mode is Mode.AVOID and (not inside or depth <= tol):
            mode = Mode.RETURN
        elif mode is Mode.RETURN and inside and depth > tol:
            mode = Mode.AVOID
        self._mode = mode

        if p.compensate_envelope_growth:
            h0 += (n0 - q0) * p.eps0_rad * p.saa_rate_hz / shape.radius_rad
            h1 += (n1 - q1) * p.eps0_rad * p.saa_rate_hz / shape.radius_rad
        q_n, de_dt_hat, q_d = np.array((n0, n1)), np.array((h0, h1)), _NAN2
        if mode is Mode.MONITOR:
            rates = _IDLE_RATES
        else:
            u, v, w = floats(own.velocity_body_m_s)  # finite: the estimator checked
            if mode is Mode.AVOID:
                omega = avoidance_omega(n0, n1, h0, h1, u, v, w, p.lambda1_1_s, d_m)
            else:
                position = _finite_vector("own.position_ned_m", own.position_ned_m, 3)
                attitude = _finite_vector(
                    "own attitude (roll, pitch, yaw)", (own.roll_rad, own.pitch_rad, own.yaw_rad), 3
                )
                az, el, d_c = return_bearing_xyz(waypoint, position, *attitude)
                omega = returning_omega(az, el, d_c, u, v, w, p.lambda2_1_s)
                q_d = np.array((az, el))
            rates = saturated(*omega, p.pitch_rate_limit_rad_s, p.yaw_rate_limit_rad_s)
        return self._track.tracked_command(t_s, mode, rates, shape, q, q_dot, q_n, de_dt_hat, q_d, inside)
