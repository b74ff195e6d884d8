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

Everything else (estimator, trigger, eqs. 10 and 17, rate limits, Command, Mode) is the paper's: ``EnvelopeVariant``
is a ``Supervisor`` whose hooks (``saa_core.supervisor``) each change is one override of.
"""

from __future__ import annotations

import math

from saa_core.camera import PinholeCamera
from saa_core.controllers import RateCommand, saturate
from saa_core.envelope import EnvelopeShape, Location
from saa_core.estimator import BearingEstimate
from saa_core.kinematics import line_of_sight_rate
from saa_core.looming import LoomingEstimator, miss_in_sizes
from saa_core.params import SAAParams
from saa_core.supervisor import (
    NAN_PAIR,
    Decision,
    EnvelopeFrame,
    IntruderTrack,
    Mode,
    StepInputs,
    Supervisor,
    Switches,
)
from saa_core.types import Bearing, OwnState


class _PassedView:
    """The loss test's "view" for a remembered track: anything not yet abeam. Detections still come only from the
    real camera, which the sensor applies; this only stops the track from ending at the view's edge."""

    def __init__(self, passed_azimuth_rad: float) -> None:
        self.passed_azimuth_rad = passed_azimuth_rad

    def in_view(self, azimuth_rad, elevation_rad) -> bool:
        return bool(abs(float(azimuth_rad)) < self.passed_azimuth_rad and abs(float(elevation_rad)) < 1.4)


def _remembering_track(params: SAAParams, camera: PinholeCamera, memory_s: float, passed_azimuth_rad: float):
    """The memory's track: lost only after ``memory_s`` without a detection or once abeam (``_PassedView``);
    detections still come only from the real camera's view."""
    frames = int(math.ceil(memory_s * params.saa_rate_hz))
    track = IntruderTrack(params.replace(max_missed_frames=frames), _PassedView(passed_azimuth_rad))
    track.estimator.in_view = camera.in_view
    return track


def _check_options(options: dict) -> None:
    """A ValueError naming the first bad option of ``EnvelopeVariant``."""
    for name in (
        "margin_rad",
        "memory_s",
        "level_gain_1_s",
        "tau_trigger_s",
        "miss_trigger_sizes",
        "miss_clear_sizes",
        "confidence_sigmas",
    ):
        value = options[name]
        if not (math.isfinite(value) and value >= 0.0):
            raise ValueError(f"{name} must be finite and non-negative, got {value!r}")
    if not (math.radians(60.0) <= options["passed_azimuth_rad"] <= math.pi):
        raise ValueError(f"passed_azimuth_rad must lie in [pi/3, pi], got {options['passed_azimuth_rad']!r}")
    if options["turn_rule"] not in ("away", "drift"):
        raise ValueError(f"turn_rule must be 'away' or 'drift', got {options['turn_rule']!r}")
    pitch = options["escape_pitch_rad"]
    if not (math.isfinite(pitch) and 0.0 <= pitch <= math.radians(30.0)):
        raise ValueError(f"escape_pitch_rad must lie in [0, 0.52], got {pitch!r}")
    clear, trigger = options["miss_clear_sizes"], options["miss_trigger_sizes"]
    if clear < trigger:
        raise ValueError(f"miss_clear_sizes ({clear!r}) must be >= miss_trigger_sizes ({trigger!r})")


def horizontal_exit(shape: EnvelopeShape) -> float:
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


class EnvelopeVariant(Supervisor):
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
        _check_options(locals())
        self.memory, self.wait, self.margin_rad, self.horizontal = memory, wait, margin_rad, horizontal
        self.level_gain_1_s = level_gain_1_s
        self.turn_rule, self.escape_pitch_rad = turn_rule, escape_pitch_rad
        self.confidence_sigmas = confidence_sigmas
        self._climb_sign = 0.0  # the looming escape's latched vertical direction (+1 up); 0: level
        self.looming, self.tau_trigger_s = looming, tau_trigger_s
        self.miss_trigger_sizes, self.miss_clear_sizes = miss_trigger_sizes, miss_clear_sizes
        self._loom = LoomingEstimator(looming_window_s, max(3, int(round(0.5 * looming_window_s * params.saa_rate_hz))))
        self._turn_sign = 0.0  # the looming escape's latched direction (+1 right); 0: none
        self.miss_sizes = math.nan  # the latest predicted miss in intruder sizes (telemetry)
        self._verdict = (False, False)  # the looming fit's (threat, clear) of this frame
        super().__init__(
            params, camera, _remembering_track(params, camera, memory_s, passed_azimuth_rad) if memory else None
        )

    # Looming: every tracked frame, and the track's end.

    def _observe(self, t_s: float, est: BearingEstimate, bearing: Bearing | None, own: OwnState) -> bool:
        """Feed the looming fit; the track also ends once the image shrinks (passed), with ``memory``."""
        if not self.looming:
            return False
        self._loom.update(t_s, bearing.size_rad if (est.updated and bearing is not None) else math.nan)
        threat, clear, passed = self._looming_verdict(est, own)
        self._verdict = (threat, clear)
        return passed and self.memory

    def _forget(self) -> None:
        super()._forget()
        self._loom.reset()
        self._turn_sign = self._climb_sign = 0.0

    def _decide(self, t_s: float, est: BearingEstimate, own: OwnState, inputs: StepInputs) -> Decision:
        decision = super()._decide(t_s, est, own, inputs)
        decision.telemetry.update(tau_s=self._loom.tau_s, miss_sizes=self.miss_sizes)
        return decision

    # The envelope's hooks.

    def _grows(self, est: BearingEstimate) -> bool:
        return est.updated or not self.memory

    def _servo(self, shape: EnvelopeShape) -> EnvelopeShape:
        if self.margin_rad == 0.0:
            return shape
        return EnvelopeShape(
            shape.centre_rad, shape.radius_rad + self.margin_rad, shape.q_dot_rad_s, shape.alpha_s, shape.ellipse_active
        )

    def _aim(self, servo: EnvelopeShape, aim: Location) -> tuple[float, float]:
        if self.horizontal and aim.inside:
            return horizontal_exit(servo), 0.0
        return aim.nearest_azimuth_rad, aim.nearest_elevation_rad

    def _switches(self, frame: EnvelopeFrame) -> Switches:
        trigger, leave, enter = super()._switches(frame)
        if self.margin_rad > 0.0:  # a band of +-margin/2 about L's boundary; the servo aims beyond its far edge
            signed = frame.nose.signed_distance_rad
            leave, enter = signed >= 0.5 * self.margin_rad, signed <= -0.5 * self.margin_rad
        threat, clear = self._verdict if self.looming else (False, False)
        if clear:  # a predicted clear miss vetoes the envelope
            trigger, leave, enter = False, True, False
        if threat:  # a predicted near miss triggers whatever the envelope's radius, and holds the escape
            trigger, leave, enter = True, False, True
        return Switches(trigger, leave, enter)

    def _on_mode(self, mode: Mode, est: BearingEstimate, own: OwnState) -> None:
        """Latch the looming escape's directions on entering AVOID on a threat; clear them outside AVOID."""
        if mode is Mode.AVOID and self.looming and self._verdict[0] and self._turn_sign == 0.0:
            self._turn_sign, self._climb_sign = self._escape_signs(est, own)
        elif mode is not Mode.AVOID:
            self._turn_sign = self._climb_sign = 0.0

    def _avoid_rates(self, e0: float, e1: float, h0: float, h1: float, own: OwnState, d_m: float) -> RateCommand:
        p = self.params
        if self._turn_sign != 0.0:  # the looming escape: full-rate turn, pitch to the escape attitude
            pitch_target = self._climb_sign * self.escape_pitch_rad
            return saturate(
                self.level_gain_1_s * (pitch_target - own.pitch_rad), self._turn_sign * p.yaw_rate_limit_rad_s, p
            )
        rates = super()._avoid_rates(e0, e1, h0, h1, own, d_m)
        if self.horizontal:
            return saturate(-self.level_gain_1_s * own.pitch_rad, rates.yaw_rate_rad_s, p)
        return rates

    def _return_rates(self, own: OwnState, waypoint_ned_m):
        if not self.wait:
            return super()._return_rates(own, waypoint_ned_m)
        level = -self.level_gain_1_s * own.pitch_rad if self.horizontal else 0.0
        return (saturate(level, 0.0, self.params) if level else RateCommand(0.0, 0.0, False)), NAN_PAIR

    # Looming's geometry.

    def _line_of_sight_rate(self, est: BearingEstimate, own: OwnState) -> tuple[float, float]:
        """The bearing rate not caused by own rotation (az, el components; rad/s)."""
        _, q_rate, r_rate = (float(x) for x in own.body_rates_rad_s)
        return line_of_sight_rate(
            est.azimuth_rad, est.elevation_rad, est.azimuth_rate_rad_s, est.elevation_rate_rad_s, q_rate, r_rate
        )

    def _looming_verdict(self, est: BearingEstimate, own: OwnState) -> tuple[bool, bool, bool]:
        """``(threat, clear, passed)`` from the looming fit; all False while the size is not resolved."""
        self.miss_sizes = math.nan
        rate, sigma = self._loom.rate_1_s, self._loom.rate_sigma_1_s
        if math.isnan(rate):
            return False, False, False
        passed = rate < -max(2.0 * sigma, 0.01)  # the image shrinks: past the closest approach
        u_az, u_el = self._line_of_sight_rate(est, own)
        omega = math.hypot(u_az * math.cos(est.elevation_rad), u_el)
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
        az, el = est.azimuth_rad, est.elevation_rad
        ce = math.cos(el)
        u_az, u_el = self._line_of_sight_rate(est, own)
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
