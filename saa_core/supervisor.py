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

One machine. ``TrackingLogic.step`` is the frame every avoidance rule shares (inputs checked, the track updated,
IDLE without a track, DONE on its loss); a rule supplies ``_decide`` (mode, rates, telemetry of a tracked frame).
``Supervisor`` is the envelope method's ``_decide``; the variants (``saa_core.variants``) extend it through its
named hooks, each a no-op or the paper's rule here: ``_grows`` (does L grow this frame), ``_servo`` (the shape the
servo aims at), ``_aim`` (the aim point q_n), ``_switches`` (trigger, leave, enter), ``_avoid_rates`` and
``_return_rates`` (the laws), ``_on_mode`` (after the transition); ``_observe`` and ``_forget`` run every tracked
frame and at a track's end; a variant adds telemetry by extending ``_decide``.

Envelope growth. eq. 1 grows the radius by eps0 every frame, which moves q_n away from the centre at
``eps0 * rate / r`` times ``q_n - q`` (exact for the circle, the proportions of O u S being kept). This rate is
known onboard; with ``compensate_envelope_growth`` it is added to the estimator's de/dt, otherwise the servo error
settles at ``growth / lambda1`` instead of converging.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from saa_core.camera import PinholeCamera
from saa_core.controllers import (
    RateCommand,
    avoidance_omega,
    design_range_m,
    return_bearing,
    returning_omega,
    saturate,
)
from saa_core.envelope import DynamicEnvelope, EnvelopeShape, Location
from saa_core.estimator import BearingEstimate, BearingEstimator
from saa_core.latency import AttitudeHistory
from saa_core.params import SAAParams
from saa_core.types import Bearing, OwnState, field_names, floats, frozen_record

NAN_PAIR = np.full(2, np.nan)  # telemetry where a pair is undefined (read only)
NAN_PAIR.flags.writeable = False
# The radius is a running sum of eps0 steps; without this slack 0.1 + 25 * 0.01 = 0.35000000000000003 would count
# as "r > r_th = 0.35" one frame early.
_RADIUS_SLACK_RAD = 1e-9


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
    q=NAN_PAIR,
    q_dot=NAN_PAIR,
    q_n=NAN_PAIR,
    e=NAN_PAIR,
    de_dt_hat=NAN_PAIR,
    q_d=NAN_PAIR,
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


class TrackUpdate(NamedTuple):
    estimate: BearingEstimate | None  # None while there is no track
    lost: bool  # the track just ended (call ``IntruderTrack.drop`` after building this frame's command)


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

    def update(self, t_s: float, bearing: Bearing | None, own: OwnState, range_m: float | None = None) -> TrackUpdate:
        """This frame's estimate (None while there is no track) and whether the track just ended."""
        est = self.estimator.step(t_s, self._to_now(bearing, own), own, range_m)
        if est is None:
            return TrackUpdate(None, False)
        if est.consecutive_misses > self.params.max_missed_frames:
            return TrackUpdate(est, True)
        return TrackUpdate(est, not est.updated and not self.camera.in_view(est.azimuth_rad, est.elevation_rad))

    def _to_now(self, bearing: Bearing | None, own: OwnState) -> Bearing | None:
        if self._history is not None and (bearing is None or math.isfinite(bearing.t_s)):
            return self._history.to_now(bearing, own)
        return bearing

    def drop(self) -> None:
        self._dropped_before += self.estimator.n_dropped
        self._gated_before += self.estimator.n_gated
        self.estimator.reset()

    def command(
        self, t_s: float, mode: Mode, rates: RateCommand | None = None, telemetry: dict | None = None
    ) -> Command:
        """This frame's ``Command``: flying ``rates`` (the logic is active) or, without them, inactive; the fields
        in ``telemetry`` replace the NaN defaults."""
        telemetry = telemetry or {}
        if not telemetry.keys() <= _COMMAND_FIELDS:  # what Command(**values) would refuse
            raise TypeError(f"Command has no field(s) {sorted(telemetry.keys() - _COMMAND_FIELDS)}")
        est = self.estimator
        values = {
            **_INACTIVE,
            **telemetry,
            "t_s": t_s,
            "mode": mode,
            "consecutive_misses": est.consecutive_misses,
            "n_dropped": self._dropped_before + est.n_dropped,
            "n_gated": self._gated_before + est.n_gated,
        }
        if rates is not None:
            values["active"] = True
            values["pitch_rate_rad_s"], values["yaw_rate_rad_s"], values["saturated"] = rates
        return frozen_record(Command, values)


class StepInputs(NamedTuple):
    waypoint_ned_m: tuple[float, float, float]  # the return waypoint P^d
    design_range_m: float  # the range the laws assume (``controllers.design_range_m``)


def validate_step_inputs(t_s: float, waypoint_ned_m, range_m: float | None, params: SAAParams) -> StepInputs:
    """The checks every ``step`` makes before touching its state; the waypoint as floats and the laws' range."""
    if not math.isfinite(t_s):
        raise ValueError(f"t_s must be finite, got {t_s!r}")
    waypoint = _finite_vector("waypoint_ned_m", waypoint_ned_m, 3)
    return StepInputs(waypoint, params.d_min_m if range_m is None else design_range_m(params, range_m))


class Decision(NamedTuple):
    """What a rule decides on a tracked frame."""

    mode: Mode
    rates: RateCommand | None  # None: inactive (MONITOR)
    telemetry: dict  # Command fields beyond the rates


class TrackingLogic:
    """The frame loop of every avoidance rule (module docstring); subclasses implement ``_decide``."""

    def __init__(self, params: SAAParams, camera: PinholeCamera, track: IntruderTrack | None = None) -> None:
        self.params = params
        self.camera = camera
        self._track = IntruderTrack(params, camera) if track is None else track
        self._mode = Mode.IDLE

    @property
    def mode(self) -> Mode:
        return self._mode

    @property
    def max_missed_frames(self) -> int:
        """Frames without an accepted detection after which the track is lost."""
        return self._track.params.max_missed_frames

    def step(
        self, t_s: float, bearing: Bearing | None, own: OwnState, waypoint_ned_m, range_m: float | None = None
    ) -> Command:
        """One frame at ``t_s`` with this frame's detection (or None) and the return waypoint P^d (NED, m).

        ``range_m``: the true intruder range (m), a stress-test oracle. Given, it replaces ``d_min`` in the
        avoidance law's C_v (eq. 9) and in the estimator's de/dt; ``None`` (default) is the paper's method.
        """
        inputs = validate_step_inputs(t_s, waypoint_ned_m, range_m, self.params)
        if self._mode is Mode.DONE:
            self._mode = Mode.IDLE
        est, lost = self._track.update(t_s, bearing, own, range_m)
        if est is None:
            self._mode = Mode.IDLE
            self._forget()
            return self._track.command(t_s, Mode.IDLE)
        if self._observe(t_s, est, bearing, own) or lost:
            cmd = self._track.command(t_s, Mode.DONE, telemetry={"q": est.q, "q_dot": est.q_dot})
            self._track.drop()
            self._forget()
            self._mode = Mode.DONE
            return cmd
        mode, rates, telemetry = self._decide(t_s, est, own, inputs)
        self._mode = mode
        return self._track.command(t_s, mode, rates, telemetry)

    def _observe(self, t_s: float, est: BearingEstimate, bearing: Bearing | None, own: OwnState) -> bool:
        """Every tracked frame, before the loss test; True ends the track as well (default: nothing)."""
        return False

    def _forget(self) -> None:
        """No track this frame, or the track just ended: forget per-track state (default: nothing)."""

    def _decide(self, t_s: float, est: BearingEstimate, own: OwnState, inputs: StepInputs) -> Decision:
        raise NotImplementedError


class Switches(NamedTuple):
    """The transition conditions of a frame (module docstring)."""

    trigger: bool  # MONITOR -> AVOID
    leave: bool  # AVOID -> RETURN
    enter: bool  # RETURN -> AVOID


class EnvelopeFrame(NamedTuple):
    """The envelope's geometry on one frame."""

    shape: EnvelopeShape  # L
    nose: Location  # the forward direction [0, 0] relative to L
    servo: EnvelopeShape  # the shape the servo aims at (L, unless a variant inflates it)
    aim_rad: tuple[float, float]  # q_n, the servo's aim point; e = q_n - s* with s* = [0, 0]
    depth_rad: float  # |q_n|: the nose's distance from the servo's boundary
    grew: bool  # L grew this frame


def next_mode(mode: Mode, switches: Switches) -> Mode:
    """The transition of the module docstring (IDLE is MONITOR once a track exists)."""
    if mode is Mode.IDLE:
        mode = Mode.MONITOR
    if mode is Mode.MONITOR and switches.trigger:
        return Mode.AVOID
    if mode is Mode.AVOID and switches.leave:
        return Mode.RETURN
    if mode is Mode.RETURN and switches.enter:
        return Mode.AVOID
    return mode


class Supervisor(TrackingLogic):
    """The paper's envelope method: the state machine of the module docstring."""

    def __init__(self, params: SAAParams, camera: PinholeCamera, track: IntruderTrack | None = None) -> None:
        super().__init__(params, camera, track)
        self._envelope = DynamicEnvelope(params.r0_rad, params.eps0_rad, params.eps1_rad_s, params.alpha_s)

    def _forget(self) -> None:
        self._envelope.eliminate()

    def _decide(self, t_s: float, est: BearingEstimate, own: OwnState, inputs: StepInputs) -> Decision:
        frame = self._envelope_frame(est)
        mode = next_mode(self._mode, self._switches(frame))
        self._on_mode(mode, est, own)
        n0, n1 = frame.aim_rad
        h0, h1 = self._de_dt_hat(est, frame)
        q_d = NAN_PAIR
        if mode is Mode.MONITOR:
            rates = None
        elif mode is Mode.AVOID:
            rates = self._avoid_rates(n0, n1, h0, h1, own, inputs.design_range_m)
        else:
            rates, q_d = self._return_rates(own, inputs.waypoint_ned_m)
        shape, q_n = frame.shape, np.array((n0, n1))
        telemetry = {
            "radius_rad": shape.radius_rad,
            "a_rad": shape.semi_major_rad,
            "b_rad": shape.semi_minor_rad,
            "ellipse_active": shape.ellipse_active,
            "q": est.q,
            "q_dot": est.q_dot,
            "q_n": q_n,
            "e": q_n,
            "de_dt_hat": np.array((h0, h1)),
            "q_d": q_d,
            "forward_in_envelope": frame.nose.inside,
        }
        return Decision(mode, rates, telemetry)

    def _envelope_frame(self, est: BearingEstimate) -> EnvelopeFrame:
        grew = self._grows(est)
        q, q_dot = (est.azimuth_rad, est.elevation_rad), (est.azimuth_rate_rad_s, est.elevation_rate_rad_s)
        shape = self._envelope.update(q, q_dot, grew)
        nose = shape.locate()
        servo = self._servo(shape)
        aim = nose if servo is shape else servo.locate()
        n0, n1 = self._aim(servo, aim)
        return EnvelopeFrame(shape, nose, servo, (n0, n1), math.hypot(n0, n1), grew)

    def _de_dt_hat(self, est: BearingEstimate, frame: EnvelopeFrame) -> tuple[float, float]:
        """The estimator's de/dt plus, with ``compensate_envelope_growth``, the aim point's drift as L grows
        (module docstring)."""
        p, (n0, n1) = self.params, frame.aim_rad
        h0, h1 = est.de_dt_azimuth_rad_s, est.de_dt_elevation_rad_s
        if p.compensate_envelope_growth and frame.grew:
            r = frame.servo.radius_rad
            h0 += (n0 - est.azimuth_rad) * p.eps0_rad * p.saa_rate_hz / r
            h1 += (n1 - est.elevation_rad) * p.eps0_rad * p.saa_rate_hz / r
        return h0, h1

    # The hooks (module docstring): the paper's rules.

    def _grows(self, est: BearingEstimate) -> bool:
        return True

    def _servo(self, shape: EnvelopeShape) -> EnvelopeShape:
        return shape

    def _aim(self, servo: EnvelopeShape, aim: Location) -> tuple[float, float]:
        return aim.nearest_azimuth_rad, aim.nearest_elevation_rad

    def _switches(self, frame: EnvelopeFrame) -> Switches:
        inside, deep = frame.nose.inside, frame.depth_rad > self.params.return_tolerance_rad
        trigger = inside and frame.shape.radius_rad > self.params.r_th_rad + _RADIUS_SLACK_RAD
        return Switches(trigger, not inside or not deep, inside and deep)  # (trigger, leave, enter)

    def _on_mode(self, mode: Mode, est: BearingEstimate, own: OwnState) -> None:
        """After this frame's transition to ``mode`` (default: nothing)."""

    def _avoid_rates(self, e0: float, e1: float, h0: float, h1: float, own: OwnState, d_m: float) -> RateCommand:
        """eq. 10 with the servo error ``e`` and ``de/dt_hat``, saturated."""
        velocity = floats(own.velocity_body_m_s)  # finite: the estimator checked
        p = self.params
        return saturate(*avoidance_omega((e0, e1), (h0, h1), velocity, p.lambda1_1_s, d_m), p)

    def _return_rates(self, own: OwnState, waypoint_ned_m) -> tuple[RateCommand, np.ndarray]:
        """eq. 17 towards the return waypoint, saturated, and the waypoint's bearing q_d."""
        position = _finite_vector("own.position_ned_m", own.position_ned_m, 3)
        attitude = _finite_vector("own attitude (roll, pitch, yaw)", (own.roll_rad, own.pitch_rad, own.yaw_rad), 3)
        az, el, d_c = return_bearing(waypoint_ned_m, position, *attitude)
        velocity = _finite_vector("own.velocity_body_m_s", own.velocity_body_m_s, 3)
        p = self.params
        return saturate(*returning_omega((az, el), d_c, velocity, p.lambda2_1_s), p), np.array((az, el))
