"""The paper's envelope method under the readings its text leaves open after the SAA ends.

Remark 3 ends the SAA when the intruder leaves the view; the paper then says only that the host "returned to the
desired trajectory". What it flies in between decides the separation (``docs/paper-comparison.md``), so each
reading is an option, ``SAAParams.after_end``:

    "path"         the host's path follower takes over at once (the logic is inactive): ``Supervisor`` exactly.
    "eq17"         the returning law (eq. 17) keeps pointing the nose at the return waypoint P^d
                   (``SAAParams.return_waypoint_m`` ahead on the path) until the next avoidance.
    "hold"         the heading (and pitch attitude) is held, zero body rates, for ``hold_s`` after the end; then
                   the path follower.
    "latched_off"  after its first end the SAA never acts again (it keeps tracking, for the log).

While it flies a post-end manoeuvre ("eq17", "hold") the logic is active in mode RETURN with
``returning_after_loss`` set, from the very frame the intruder is lost (which is therefore reported as that RETURN,
not as DONE: the host must not fly one frame of path following in between). A new intruder's envelope may grow
meanwhile (telemetry shows it) and its trigger starts a normal AVOID; the loss of such a track, if it never
triggered, does not interrupt the manoeuvre. (Without this, an intruder lingering at the edge of the view is
re-detected and lost again every second, and each loss frame's path-following command unwinds the held heading.)
"""

from __future__ import annotations

import math

from saa_core.supervisor import Command, Mode, Supervisor, validate_step_inputs
from saa_core.types import Bearing, OwnState, replaced

_TIME_SLACK_S = 1e-9
# The held heading: zero body rates, flown in RETURN as a post-end manoeuvre (the same for every frame).
_HOLD_FIELDS = dict(
    mode=Mode.RETURN, active=True, pitch_rate_rad_s=0.0, yaw_rate_rad_s=0.0, saturated=False, returning_after_loss=True
)


class EnvelopeReading(Supervisor):
    """``Supervisor`` with the post-end behaviour ``params.after_end`` (identical to it for "path")."""

    def __init__(self, params, camera) -> None:
        super().__init__(params, camera)
        self._acted = False  # the current track has flown an avoidance
        self._t_end_s = math.nan  # when the last avoiding track ended; NaN: no post-end manoeuvre pending
        self._ended_once = False

    def step(
        self, t_s: float, bearing: Bearing | None, own: OwnState, waypoint_ned_m, range_m: float | None = None
    ) -> Command:
        cmd = super().step(t_s, bearing, own, waypoint_ned_m, range_m)
        after = self.params.after_end
        if cmd.mode is Mode.DONE:
            if self._acted:
                self._t_end_s, self._ended_once = t_s, True
            self._acted = False
        elif after == "latched_off" and self._ended_once:
            if not cmd.active:
                return cmd
            return replaced(
                cmd, mode=Mode.MONITOR, active=False, pitch_rate_rad_s=0.0, yaw_rate_rad_s=0.0, saturated=False
            )
        elif cmd.active:
            self._acted, self._t_end_s = True, math.nan
            return cmd
        if after in ("path", "latched_off") or math.isnan(self._t_end_s):
            return cmd
        return self._after_end(cmd, t_s, own, waypoint_ned_m, range_m)

    def _after_end(self, cmd: Command, t_s: float, own: OwnState, waypoint_ned_m, range_m) -> Command:
        """The post-end manoeuvre on this frame, or ``cmd`` (inactive) once it is over."""
        if self.params.after_end == "hold":
            if t_s - self._t_end_s >= self.params.hold_s - _TIME_SLACK_S:
                self._t_end_s = math.nan
                return cmd
            return replaced(cmd, **_HOLD_FIELDS)
        # "eq17": the RETURN mode's law, continued
        rates, q_d = self._return_rates(
            own, validate_step_inputs(t_s, waypoint_ned_m, range_m, self.params).waypoint_ned_m
        )
        return replaced(
            cmd,
            mode=Mode.RETURN,
            active=True,
            pitch_rate_rad_s=rates.pitch_rate_rad_s,
            yaw_rate_rad_s=rates.yaw_rate_rad_s,
            saturated=rates.saturated,
            returning_after_loss=True,
            q_d=q_d,
        )
