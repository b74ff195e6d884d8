"""An example plug-in avoidance logic: turn away from an intruder that stays near the nose.

It implements the template of ``saa_core.logic`` (interface version 1) with nothing but the public helpers there:
``validate_step_inputs`` for the checks every ``step`` makes and ``template_command`` for a ``Command`` without
an envelope. It keeps its own track (no filter): the last accepted bearing and a rate from the last two.

    MONITOR  a track exists (a detection in view within the last ``params.max_missed_frames`` frames);
    AVOID    the track has persisted ``persist_frames`` frames and its azimuth is within ``clear_azimuth_rad`` of
             the nose: yaw at ``turn_rate_rad_s`` away from it (intruder right -> turn left; left or dead ahead ->
             turn right), the side latched for the track, the rate capped at ``params.yaw_rate_limit_rad_s``;
    DONE     on the (max_missed_frames + 1)-th frame in a row without a detection; IDLE on the next.
"""

from __future__ import annotations

import math

from saa_core.camera import PinholeCamera
from saa_core.logic import LOGIC_INTERFACE_VERSION, LogicParameter, template_command, validate_step_inputs
from saa_core.params import SAAParams
from saa_core.supervisor import Command, Mode
from saa_core.types import Bearing, OwnState

__version__ = "1.0.0"


class TurnAwayLogic:
    """Yaw away from a persistent intruder near the nose; see the module docstring."""

    interface_version = LOGIC_INTERFACE_VERSION
    parameters = (
        LogicParameter("turn_rate_rad_s", 0.3, low=0.01, high=1.0, doc="yaw rate of the turn (capped by the SAA's)"),
        LogicParameter("clear_azimuth_rad", 0.6, low=0.05, high=1.5, doc="turn while the intruder is nearer the nose"),
        LogicParameter("persist_frames", 5, low=1, high=100, doc="frames a track must exist before a turn"),
    )

    def __init__(
        self,
        params: SAAParams,
        camera: PinholeCamera,
        turn_rate_rad_s: float = 0.3,
        clear_azimuth_rad: float = 0.6,
        persist_frames: int = 5,
    ) -> None:
        self.params, self.camera = params, camera
        self.turn_rate_rad_s = min(turn_rate_rad_s, params.yaw_rate_limit_rad_s)
        self.clear_azimuth_rad = clear_azimuth_rad
        self.persist_frames = persist_frames
        self.n_dropped = 0
        self._forget()

    def _forget(self) -> None:
        self._q = self._q_dot = (math.nan, math.nan)
        self._t_last_s = math.nan
        self._frames = self._misses = 0
        self._side = 0.0  # +1 turn right, -1 turn left; 0 until the first turn of this track
        self._done = False

    def _accept(self, t_s: float, bearing: Bearing | None) -> bool:
        """Take this frame's detection if it is a usable one (finite, in view); count a dropped one."""
        if bearing is None:
            return False
        az, el = bearing.azimuth_rad, bearing.elevation_rad
        if not (math.isfinite(az) and math.isfinite(el) and self.camera.in_view(az, el)):
            self.n_dropped += 1
            return False
        if self._frames and t_s > self._t_last_s:
            dt = t_s - self._t_last_s
            self._q_dot = ((az - self._q[0]) / dt, (el - self._q[1]) / dt)
        elif not self._frames:
            self._q_dot = (0.0, 0.0)
        self._q, self._t_last_s = (az, el), t_s
        return True

    def step(
        self, t_s: float, bearing: Bearing | None, own: OwnState, waypoint_ned_m, range_m: float | None = None
    ) -> Command:
        validate_step_inputs(t_s, waypoint_ned_m, range_m, self.params)
        if self._done:
            self._forget()
        if self._accept(t_s, bearing):
            self._frames, self._misses = self._frames + 1, 0
        elif self._frames:
            self._misses += 1
        telemetry = dict(n_dropped=self.n_dropped, consecutive_misses=self._misses)
        if not self._frames:
            return template_command(t_s, Mode.IDLE, **telemetry)
        track = dict(q=self._q, q_dot=self._q_dot, **telemetry)
        if self._misses > self.params.max_missed_frames:
            self._done = True
            return template_command(t_s, Mode.DONE, **track)
        azimuth = self._q[0]
        if self._frames < self.persist_frames or abs(azimuth) > self.clear_azimuth_rad:
            return template_command(t_s, Mode.MONITOR, **track)
        if self._side == 0.0:
            self._side = -1.0 if azimuth > 0.0 else 1.0
        saturated = self.turn_rate_rad_s >= self.params.yaw_rate_limit_rad_s
        return template_command(t_s, Mode.AVOID, 0.0, self._side * self.turn_rate_rad_s, saturated=saturated, **track)
