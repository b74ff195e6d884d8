"""Variants of the envelope method that attack its measured failure causes (reasoning: ``docs/method-variants.md``).

One class, ``EnvelopeVariant``, the paper's envelope and laws with four switchable changes; the registry of
``saa_core.logic`` names the combinations that are studied:

    memory             the track and its envelope survive the intruder leaving the view. The bearing is predicted
                       (gyro rates and the estimated line-of-sight rate) and a re-detection continues the same
                       track instead of restarting at r0. The envelope grows only on frames with an accepted
                       detection (persistence in view is the paper's evidence of threat; time out of view is not).
                       The track ends when the predicted bearing is abeam (``|az| > passed_azimuth_rad``): the
                       intruder has passed; or after ``memory_s`` without a detection.
    wait               the return waits for the threat to clear: in RETURN the heading is held (zero rates) while
                       a track exists; the path is resumed only once the intruder has passed (with ``memory``) or
                       left the view.
    margin_rad         hysteresis instead of chattering: the servo aims ``margin_rad`` outside the envelope (its
                       nearest point is taken on L inflated by the margin); AVOID -> RETURN once the nose is outside
                       L by half the margin, RETURN -> AVOID only once it is inside L again. The paper's band is
                       0.02 rad either side of the boundary, which the nose rides, switching every few frames.
    horizontal         commands the airframe can fly: escape in azimuth only, to the nearer side where the
                       horizontal line through the nose leaves L; the pitch rate only levels the nose
                       (``level_gain_1_s``). A small fixed wing has ~5x more turn than climb authority, and its
                       pitch attitude limit (20 deg for host_uav) cuts any sustained pitch-rate command to zero.
    looming            where the camera resolves the intruder's size, time to contact and the miss it predicts
                       (``saa_core.looming``: miss in intruder sizes from tau and the line-of-sight rate) decide
                       instead of the envelope's growth: AVOID once tau < ``tau_trigger_s`` and the predicted
                       miss < ``miss_trigger_sizes``, whatever the envelope's radius; RETURN once the miss exceeds
                       ``miss_clear_sizes``; the escape is a full-rate turn (``turn_rule``: away from the
                       intruder's side, or against its line-of-sight drift), with ``escape_pitch_rad`` a climb or
                       dive against its vertical drift, directions latched for the manoeuvre; the
                       threat has passed once the image shrinks. A predicted clear miss also vetoes the
                       envelope's trigger. Each decision waits until it holds at ``confidence_sigmas`` of the
                       fit's own uncertainty on tau. Unresolved or unsure: the envelope decides.

Everything else (estimator, trigger, eqs. 10 and 17, rate limits, Command, Mode) is the paper's (``Supervisor``).
"""

from __future__ import annotations

import math

import numpy as np

from saa_core.camera import PinholeCamera
from saa_core.controllers import RateCommand, avoidance_rates, return_bearing, returning_rates, saturate
from saa_core.envelope import EnvelopeShape
from saa_core.kinematics import l_w_times, trig
from saa_core.looming import LoomingEstimator, miss_in_sizes
from saa_core.params import SAAParams
from saa_core.supervisor import Command, IntruderTrack, Mode, validate_step_inputs
from saa_core.types import Bearing, OwnState

_RADIUS_SLACK_RAD = 1e-9
_NAN2 = np.full(2, np.nan)


class _PassedView:
    """The loss test's "view" for a remembered track: anything not yet abeam. Detections still come only from the
    real camera, which the sensor applies; this only stops the track from ending at the view's edge."""

    def __init__(self, passed_azimuth_rad: float) -> None:
        self.passed_azimuth_rad = passed_azimuth_rad

    def in_view(self, azimuth_rad, elevation_rad) -> bool:
        return bool(abs(float(azimuth_rad)) < self.passed_azimuth_rad and abs(float(elevation_rad)) < 1.4)


def _horizontal_exit(shape: EnvelopeShape) -> float:
    """Azimuth of the nearer point where the horizontal line through the nose leaves L (the nose is inside L)."""
    best = math.inf
    for sign in (1.0, -1.0):
        lo, hi = 0.0, 0.1
        while shape.contains((sign * hi, 0.0)) and hi < 2 * math.pi:
            lo, hi = hi, 2.0 * hi
        for _ in range(50):
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if shape.contains((sign * mid, 0.0)) else (lo, mid)
        if hi < abs(best):
            best = sign * hi
    return best


class EnvelopeVariant:
    """The envelope method with the changes of the module docstring; with all off it flies as ``Supervisor``."""

    def __init__(
        self,
        params: SAAParams,
        camera: PinholeCamera,
        memory: bool = False,
        wait: bool = False,
        margin_rad: float = 0.0,
        horizontal: bool = False,
        passed_azimuth_rad: float = math.pi / 2,
        memory_s: float = 20.0,
        level_gain_1_s: float = 0.5,
        looming: bool = False,
        tau_trigger_s: float = 20.0,
        miss_trigger_sizes: float = 25.0,
        miss_clear_sizes: float = 40.0,
        looming_window_s: float = 3.0,
        turn_rule: str = "away",
        escape_pitch_rad: float = 0.0,
        confidence_sigmas: float = 1.0,
    ) -> None:
        for name, value in (
            ("margin_rad", margin_rad),
            ("memory_s", memory_s),
            ("level_gain_1_s", level_gain_1_s),
            ("tau_trigger_s", tau_trigger_s),
            ("miss_trigger_sizes", miss_trigger_sizes),
            ("miss_clear_sizes", miss_clear_sizes),
            ("confidence_sigmas", confidence_sigmas),
        ):
            if not (math.isfinite(value) and value >= 0.0):
                raise ValueError(f"{name} must be finite and non-negative, got {value!r}")
        if not (math.radians(60.0) <= passed_azimuth_rad <= math.pi):
            raise ValueError(f"passed_azimuth_rad must lie in [pi/3, pi], got {passed_azimuth_rad!r}")
        self.params = params
        self.camera = camera
        self.memory, self.wait, self.margin_rad, self.horizontal = memory, wait, margin_rad, horizontal
        self.level_gain_1_s = level_gain_1_s
        if turn_rule not in ("away", "drift"):
            raise ValueError(f"turn_rule must be 'away' or 'drift', got {turn_rule!r}")
        if not (math.isfinite(escape_pitch_rad) and 0.0 <= escape_pitch_rad <= math.radians(30.0)):
            raise ValueError(f"escape_pitch_rad must lie in [0, 0.52], got {escape_pitch_rad!r}")
        self.turn_rule, self.escape_pitch_rad = turn_rule, escape_pitch_rad
        self.confidence_sigmas = confidence_sigmas
        self._climb_sign = 0.0  # the looming escape's latched vertical direction (+1 up); 0: level
        if miss_clear_sizes < miss_trigger_sizes:
            raise ValueError(
                f"miss_clear_sizes ({miss_clear_sizes!r}) must be >= miss_trigger_sizes ({miss_trigger_sizes!r})"
            )
        self.looming, self.tau_trigger_s = looming, tau_trigger_s
        self.miss_trigger_sizes, self.miss_clear_sizes = miss_trigger_sizes, miss_clear_sizes
        self._loom = LoomingEstimator(looming_window_s, max(3, int(round(0.5 * looming_window_s * params.saa_rate_hz))))
        self._turn_sign = 0.0  # the looming escape's latched direction (+1 right); 0: none
        self.miss_sizes = math.nan  # the latest predicted miss in intruder sizes (telemetry)
        if memory:
            frames = int(math.ceil(memory_s * params.saa_rate_hz))
            self._track = IntruderTrack(params.replace(max_missed_frames=frames), _PassedView(passed_azimuth_rad))
            self._track.estimator.in_view = camera.in_view  # detections: only the real view's
        else:
            self._track = IntruderTrack(params, camera)
        self._radius = math.nan
        self._mode = Mode.IDLE

    @property
    def mode(self) -> Mode:
        return self._mode

    @property
    def max_missed_frames(self) -> int:
        """Frames without an accepted detection after which the track is lost (the memory, if any)."""
        return self._track.params.max_missed_frames

    def step(
        self, t_s: float, bearing: Bearing | None, own: OwnState, waypoint_ned_m, range_m: float | None = None
    ) -> Command:
        waypoint = validate_step_inputs(t_s, waypoint_ned_m, range_m, self.params)
        p = self.params
        if self._mode is Mode.DONE:
            self._mode = Mode.IDLE
        est, lost = self._track.update(t_s, bearing, own, range_m)
        if est is None:
            self._mode = Mode.IDLE
            self._loom.reset()
            return self._track.command(t_s, Mode.IDLE)
        loom_threat = loom_clear = False
        if self.looming:
            size = bearing.size_rad if (est.updated and bearing is not None) else math.nan
            self._loom.update(t_s, size)
            loom_threat, loom_clear, passed = self._looming_verdict(est, own)
            lost = lost or (passed and self.memory)
        if lost:
            cmd = self._track.command(
                t_s, Mode.DONE, q=est.q, q_dot=est.q_dot, consecutive_misses=est.consecutive_misses
            )
            self._track.drop()
            self._loom.reset()
            self._turn_sign = 0.0
            self._radius = math.nan
            self._mode = Mode.DONE
            return cmd
        if math.isnan(self._radius):
            self._radius = p.r0_rad
        elif est.updated or not self.memory:
            self._radius += p.eps0_rad
        ellipse = bool(np.hypot(*est.q_dot) > p.eps1_rad_s)
        shape = EnvelopeShape(est.q, self._radius, est.q_dot, p.alpha_s, ellipse)
        inside = shape.contains((0.0, 0.0))
        servo = (
            shape
            if self.margin_rad == 0.0
            else EnvelopeShape(est.q, self._radius + self.margin_rad, est.q_dot, p.alpha_s, ellipse)
        )
        if self.horizontal and servo.contains((0.0, 0.0)):
            q_n = np.array([_horizontal_exit(servo), 0.0])
        else:
            q_n = servo.nearest_boundary_point((0.0, 0.0))
        depth = float(np.hypot(*q_n))  # the nose's distance from the servo's boundary
        mode = Mode.MONITOR if self._mode is Mode.IDLE else self._mode
        triggered = inside and self._radius > p.r_th_rad + _RADIUS_SLACK_RAD
        if self.margin_rad > 0.0:  # a band of +-margin/2 about L's boundary; the servo aims beyond its far edge
            signed = shape.signed_distance((0.0, 0.0))
            leave = signed >= 0.5 * self.margin_rad
            enter = signed <= -0.5 * self.margin_rad
        else:
            leave = not inside or depth <= p.return_tolerance_rad
            enter = inside and depth > p.return_tolerance_rad
        if loom_clear:  # a predicted clear miss vetoes the envelope
            triggered = enter = False
            leave = True
        if loom_threat:  # a predicted near miss triggers whatever the envelope's radius, and holds the escape
            triggered = enter = True
            leave = False
        if mode is Mode.MONITOR and triggered:
            mode = Mode.AVOID
        elif mode is Mode.AVOID and leave:
            mode = Mode.RETURN
        elif mode is Mode.RETURN and enter:
            mode = Mode.AVOID
        if mode is Mode.AVOID and loom_threat and self._turn_sign == 0.0:
            self._turn_sign, self._climb_sign = self._escape_signs(est, own)
        elif mode is not Mode.AVOID:
            self._turn_sign = self._climb_sign = 0.0
        self._mode = mode
        de_dt_hat = est.de_dt.copy()
        if p.compensate_envelope_growth and (est.updated or not self.memory):
            de_dt_hat += (q_n - shape.centre_rad) * p.eps0_rad * p.saa_rate_hz / servo.radius_rad
        telemetry = dict(
            radius_rad=shape.radius_rad,
            a_rad=shape.semi_major_rad,
            b_rad=shape.semi_minor_rad,
            ellipse_active=ellipse,
            q=est.q,
            q_dot=est.q_dot,
            q_n=q_n,
            e=q_n,
            de_dt_hat=de_dt_hat,
            forward_in_envelope=inside,
            tau_s=self._loom.tau_s,
            miss_sizes=self.miss_sizes,
        )
        if mode is Mode.MONITOR:
            return self._track.command(t_s, mode, **telemetry)
        if mode is Mode.AVOID and self._turn_sign != 0.0:
            pitch_target = self._climb_sign * self.escape_pitch_rad
            rates = saturate(
                self.level_gain_1_s * (pitch_target - own.pitch_rad), self._turn_sign * p.yaw_rate_limit_rad_s, p
            )
        elif mode is Mode.AVOID:
            rates = avoidance_rates(q_n, de_dt_hat, own.velocity_body_m_s, p, range_m)
            if self.horizontal:
                rates = saturate(-self.level_gain_1_s * own.pitch_rad, rates.yaw_rate_rad_s, p)
        elif self.wait:
            level = -self.level_gain_1_s * own.pitch_rad if self.horizontal else 0.0
            rates = saturate(level, 0.0, p) if level else RateCommand(0.0, 0.0, False)
        else:
            q_d, d_c = return_bearing(waypoint, own.position_ned_m, own.roll_rad, own.pitch_rad, own.yaw_rad)
            rates = returning_rates(q_d, d_c, own.velocity_body_m_s, p)
            telemetry["q_d"] = q_d
        return self._track.flying(t_s, mode, rates, **telemetry)

    def _line_of_sight_rate(self, est, own: OwnState) -> tuple[float, float]:
        """The bearing rate not caused by own rotation (az, el components; rad/s), and its angular magnitude."""
        az, el = est.q.tolist()
        ca, sa, ce, se = trig(az, el)
        _, q_rate, r_rate = (float(x) for x in own.body_rates_rad_s)
        w0, w1 = l_w_times(ca, sa, ce, se, q_rate, r_rate)
        u_az, u_el = float(est.q_dot[0]) - w0, float(est.q_dot[1]) - w1
        return u_az, math.hypot(u_az * ce, u_el)

    def _looming_verdict(self, est, own: OwnState) -> tuple[bool, bool, bool]:
        """``(threat, clear, passed)`` from the looming fit; all False while the size is not resolved."""
        self.miss_sizes = math.nan
        rate, sigma = self._loom.rate_1_s, self._loom.rate_sigma_1_s
        if math.isnan(rate):
            return False, False, False
        passed = rate < -max(2.0 * sigma, 0.01)  # the image shrinks: past the closest approach
        _, omega = self._line_of_sight_rate(est, own)
        tau, size, k = self._loom.tau_s, self._loom.size_rad, self.confidence_sigmas
        self.miss_sizes = miss_in_sizes(tau, omega, size)
        # Decide only when the fit is sure: the miss grows with tau, so a threat needs the miss at tau's upper
        # bound below the trigger, a clear miss needs it at tau's lower bound above the clear threshold.
        hi_rate, lo_rate = rate + k * sigma, rate - k * sigma
        miss_hi = miss_in_sizes(1.0 / lo_rate if lo_rate > 0.0 else math.inf, omega, size)
        miss_lo = miss_in_sizes(1.0 / hi_rate if hi_rate > 0.0 else math.inf, omega, size)
        threat = tau < self.tau_trigger_s and miss_hi < self.miss_trigger_sizes
        clear = miss_lo > self.miss_clear_sizes
        return threat, clear, passed

    def _escape_signs(self, est, own: OwnState) -> tuple[float, float]:
        """The escape's turn (+1: right) and vertical (+1: up; 0 without ``escape_pitch_rad``) directions.

        For a constant-velocity intruder the closest-approach offset lies, to first order in the miss angle, along
        the line-of-sight drift ``tau * u`` (``saa_core.looming``), so moving the host against the drift grows
        the miss on the side where it already lies. Turn rule "drift" does that horizontally (away from the
        intruder's side when the drift over tau is below 1 deg: a collision course); "away" turns away from its
        side (against the drift only near the nose). The vertical escape is always against the vertical drift,
        or away from the intruder's elevation above the horizon (body elevation plus pitch) on a collision
        course."""
        az, el = (float(x) for x in est.q)
        ca, sa, ce, se = trig(az, el)
        w0, w1 = l_w_times(ca, sa, ce, se, float(own.body_rates_rad_s[1]), float(own.body_rates_rad_s[2]))
        u_az, u_el = float(est.q_dot[0]) - w0, float(est.q_dot[1]) - w1
        horizon_s = min(self._loom.tau_s, 30.0)
        small = math.radians(1.0)
        if self.turn_rule == "drift" and abs(u_az * ce) * horizon_s > small:
            turn = -math.copysign(1.0, u_az)
        elif abs(az) > math.radians(3.0) or u_az == 0.0:
            turn = -math.copysign(1.0, az)
        else:
            turn = -math.copysign(1.0, u_az)
        climb = 0.0
        if self.escape_pitch_rad > 0.0:
            above = el + float(own.pitch_rad)
            climb = -math.copysign(1.0, u_el if abs(u_el) * horizon_s > small else above)
        return turn, climb


PRESETS = {
    "envelope_memory": dict(memory=True),
    "envelope_wait": dict(memory=True, wait=True),
    "envelope_hysteresis": dict(margin_rad=0.05),
    "envelope_horizontal": dict(horizontal=True),
    "envelope_combined": dict(memory=True, wait=True, margin_rad=0.05, horizontal=True),
    # Tuned on study/studies/variant-eval-tune.toml (docs/method-variants.md): against the drift, no climb/dive.
    "envelope_looming": dict(memory=True, wait=True, margin_rad=0.05, horizontal=True, looming=True, turn_rule="drift"),
}


def variant_factory(name: str):
    """A constructor ``(params, camera, **options)`` for a preset name, options overriding the preset's."""
    preset = PRESETS[name]

    def build(params: SAAParams, camera: PinholeCamera, **options) -> EnvelopeVariant:
        return EnvelopeVariant(params, camera, **{**preset, **options})

    build.__name__ = name
    return build
