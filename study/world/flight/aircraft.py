"""``JSBSimAircraft``: one JSBSim 6-DOF aircraft behind the ``Vehicle`` protocol, in SI and our conventions.

The model is loaded on construction; ``reset(init)`` places it in the local NED frame around a geodetic origin
and trims it (ic + run_ic, no XML re-read; the engine still loads a fresh model per encounter, see
docs/autopilot.md). The host model carries the rate autopilot of ``aircraft/host_uav/Systems/rate_autopilot.xml``,
which runs inside JSBSim (60 Hz at the default 120 Hz step); Python only writes commands, at 10 Hz. A diverged
aircraft raises ``AircraftDiverged`` instead of returning NaN.

Local frame: position is the exact local tangent plane at the origin (``study.world.flight.geodesy``), so distances
between
aircraft are exact. Velocity and Euler angles are JSBSim's, taken w.r.t. the local NED at the aircraft; that frame
is tilted from the origin's by distance / earth radius, 0.16 mrad per km.
"""

from __future__ import annotations

import contextlib
import functools
import math
import os
import re
import sys
import tempfile
import time
from collections.abc import Iterator
from dataclasses import dataclass
from fractions import Fraction
from pathlib import Path

import jsbsim
import numpy as np

from saa_core.types import frozen_record
from study.errors import AircraftDiverged, SAAStudyError
from study.world.flight import properties as P
from study.world.flight.aircraft_registry import JSBSIM_MODELS, PROJECT_AIRCRAFT_DIR, check_aircraft, model_xml
from study.world.flight.autopilot import Line, LineHold, RateAutopilot, TurnMode, make_line_hold
from study.world.flight.geodesy import GeodeticOrigin, LocalFrame
from study.world.flight.guidance import PathFollower, StraightPath
from study.world.flight.line_guidance import GUIDANCE_STEPS, LineGuidance, has_line_guidance
from study.world.flight.state import AircraftState
from study.world.flight.vehicle import AircraftInit

BUNDLED_MODELS = JSBSIM_MODELS  # the only things taken from JSBSim's package
HOLD_RATE_HZ = 10.0  # outer-loop (line hold) rate, the SAA command rate

# JSBSim's MIL-F-8785C Dryden turbulence (atmosphere/turb-type 3, "Milspec") per level: the wind speed at 20 ft
# (low-altitude intensity, sigma_w = 0.1 W20 below 1000 ft: MIL-F-8785C 15 kt light, 30 kt moderate) and the
# probability-of-exceedance index of the high-altitude table (3 = 1e-2 light, 4 = 1e-3 moderate); between 1000 and
# 2000 ft JSBSim interpolates. docs/stress-options.md.
TURBULENCE_LEVELS = {
    "none": (0.0, 0),
    "light": (15.0 * P.KTS_M_S, 3),
    "moderate": (30.0 * P.KTS_M_S, 4),
}
TURB_TYPE_MILSPEC = 3


@dataclass(frozen=True)
class DivergenceLimits:
    """When a flight counts as lost. Rates beyond these are far outside the SAA manoeuvres (|q|, |r| <= 0.5)."""

    min_agl_m: float = 20.0
    alpha_stall_rad: float = math.radians(18.0)  # past both models' stall (host_uav 13.9 deg, c172p ~16 deg)
    stall_hold_s: float = 1.0  # alpha beyond stall for this long = stalled / spinning
    max_roll_rate_rad_s: float = 5.0
    max_pitch_yaw_rate_rad_s: float = 3.0


@dataclass(frozen=True)
class TrimPoint:
    alpha_rad: float
    pitch_rad: float
    throttle_norm: float
    pitch_trim_norm: float  # fcs/pitch-trim-cmd-norm: where JSBSim's trimmer puts the elevator
    elevator_norm: float  # fcs/elevator-cmd-norm (0 after JSBSim's trim)
    aileron_norm: float  # fcs/aileron-cmd-norm: JSBSim's trimmer writes aileron and rudder commands
    rudder_norm: float
    airspeed_m_s: float


@contextlib.contextmanager
def quiet_c_output() -> Iterator[list[str]]:
    """Send the C-level stdout and stderr to a temp file (JSBSim's banner and load messages bypass Python).

    Yields a list that receives the captured text, for error messages when something fails.
    """
    captured: list[str] = []
    for stream in (sys.stdout, sys.stderr):
        with contextlib.suppress(Exception):
            stream.flush()
    saved = [os.dup(1), os.dup(2)]
    with tempfile.TemporaryFile(mode="w+b") as sink:
        os.dup2(sink.fileno(), 1)
        os.dup2(sink.fileno(), 2)
        try:
            yield captured
        finally:
            os.dup2(saved[0], 1)
            os.dup2(saved[1], 2)
            for fd in saved:
                os.close(fd)
            sink.seek(0)
            captured.append(sink.read().decode(errors="replace"))


def refuse_output_directives(xml_path: Path) -> None:
    """Refuse a model whose top level holds JSBSim ``<output>`` directives (files, sockets): a loaded model must
    write nothing (``SAAStudyError``). Component ``<output>`` elements (an FCS property) are not directives.
    A file is parsed once per version (path, size, modification time), not on every load."""
    try:
        st = os.stat(xml_path)
    except OSError:
        st = None
    _refuse_output_directives(Path(xml_path), None if st is None else (st.st_size, st.st_mtime_ns))


@functools.lru_cache(maxsize=64)
def _refuse_output_directives(xml_path: Path, version: tuple[int, int] | None) -> None:
    import xml.etree.ElementTree as ET

    try:
        root = ET.parse(xml_path).getroot()
    except (OSError, ET.ParseError) as exc:
        raise SAAStudyError(f"{xml_path}: cannot read the aircraft model ({exc})") from None
    if root.findall("output"):
        raise SAAStudyError(
            f"{xml_path}: the model holds <output> directives (files or sockets); remove them, "
            "the study writes its own outputs"
        )


def load_fdm(model: str, aircraft_dir: Path = PROJECT_AIRCRAFT_DIR, rate_hz: float = 120.0):
    """A quiet FGFDMExec with ``model`` loaded, output directives off: a registered model
    (``study.world.flight.aircraft_registry``), or, when a caller passes its own ``aircraft_dir`` (benchmarks), a plain
    folder name in it. Never a path."""
    if Path(aircraft_dir) == PROJECT_AIRCRAFT_DIR or model in BUNDLED_MODELS:
        check_aircraft(model, "JSBSim model")
        xml_path = model_xml(model)
    elif not re.fullmatch(r"[A-Za-z0-9_-]+", str(model)):
        raise SAAStudyError(f"JSBSim model {model!r}: a model is named by its folder (letters, digits, _ and -)")
    else:
        xml_path = Path(aircraft_dir) / model / f"{model}.xml"
    refuse_output_directives(xml_path)
    with quiet_c_output() as log:
        fdm = jsbsim.FGFDMExec(jsbsim.get_default_root_dir())
        fdm.set_debug_level(0)
        fdm.disable_output()
        if model not in BUNDLED_MODELS:
            fdm.set_aircraft_path(str(aircraft_dir))
        ok = fdm.load_model(model)
        fdm.disable_output()  # again: load_model may have added the model's own output instances
    if not ok:
        raise SAAStudyError(f"JSBSim could not load model {model!r}:\n{''.join(log)}")
    fdm.set_dt(1.0 / rate_hz)
    return fdm


class JSBSimAircraft:
    """A JSBSim aircraft flying in the local NED frame; implements ``study.world.flight.vehicle.Vehicle``."""

    def __init__(
        self,
        model: str,
        origin: GeodeticOrigin | None = None,
        name: str | None = None,
        rate_hz: float = 120.0,
        limits: DivergenceLimits | None = None,
        aircraft_dir: Path = PROJECT_AIRCRAFT_DIR,
    ):
        self.model = model
        self.name = name or model
        self.rate_hz = float(rate_hz)
        self.limits = limits or DivergenceLimits()
        self.frame = LocalFrame(origin or GeodeticOrigin())
        t0 = time.perf_counter()
        self.fdm = load_fdm(model, aircraft_dir, rate_hz)
        self.load_time_s = time.perf_counter() - t0
        P.verify(self.fdm, P.CORE, model)
        has_autopilot = P.has_all(self.fdm, (P.AP_ENABLED,))  # a model with the system must have all of it
        if has_autopilot:
            P.verify(self.fdm, P.AUTOPILOT, model)
        # The in-JSBSim line guidance runs every GUIDANCE_STEPS steps: 10 Hz, the Python law's rate, at 120 Hz only.
        has_guidance = (has_autopilot and has_line_guidance(self.fdm)
                        and round(self.rate_hz / HOLD_RATE_HZ) == GUIDANCE_STEPS)  # fmt: skip
        groups = P.CORE + (P.AUTOPILOT if has_autopilot else ()) + (P.GUIDANCE if has_guidance else ())
        self.io = P.PropertyIO(self.fdm, groups)
        self.autopilot = RateAutopilot(self.io) if has_autopilot else None
        self.guidance = LineGuidance(self.io, self.frame) if has_guidance else None
        self._read_sample = self.io.reader(P.Sample)  # one read per 10 Hz check: the state and the check
        self._read_surfaces = self.io.reader(P.SurfacePositions)
        self.reset_time_s = math.nan
        self.trim: TrimPoint | None = None
        self._increments: dict[float, tuple] = {}  # per frame duration: _increment's answer
        self._check_steps = max(1, round(self.rate_hz / 10.0))  # divergence check at 10 Hz
        self._hold_steps = max(1, round(self.rate_hz / HOLD_RATE_HZ))  # line hold update at 10 Hz
        self._restart(t0_s=0.0)

    def _restart(self, t0_s: float) -> None:
        """The flight's own state, as at a reset whose JSBSim sim time is ``t0_s``."""
        self._hold: LineHold | None = None
        self._t0_s = t0_s
        self._clock_reset()
        self._stall_s = 0.0
        self._steps = 0  # JSBSim steps since the last reset
        self._end_state, self._end_steps = None, -1  # the state advance returned last, after that many steps
        self._last_check_s = 0.0

    # --- set-up ---
    def reset(
        self,
        init: AircraftInit,
        turn_mode: TurnMode = TurnMode.SKID,
        airspeed_hold: bool = True,
        wind_ned_m_s: tuple[float, float, float] = (0.0, 0.0, 0.0),
        turbulence: str = "none",
        turbulence_seed: int = 0,
    ) -> AircraftState:
        """Place, trim and release the aircraft at ``init``; reuses the loaded model.

        ``wind_ned_m_s``: a steady wind (velocity of the air mass, NED). The aircraft is trimmed in calm air, then
        re-initialised with the same attitude and air-relative velocity, its ground velocity plus the wind, so its
        airspeed is ``init.airspeed_m_s`` and its heading ``init.heading_rad`` (the ground track drifts).
        ``turbulence``: a key of ``TURBULENCE_LEVELS``, switched on after the trim, its generator seeded with
        ``turbulence_seed``. A model that has flown in wind or turbulence keeps JSBSim state of it (filter states,
        wind direction): the engine gives such encounters fresh models (``study.encounter.engine.make_vehicle``).
        """
        if turbulence not in TURBULENCE_LEVELS:
            raise ValueError(f"turbulence {turbulence!r} not one of {', '.join(TURBULENCE_LEVELS)}")
        t0 = time.perf_counter()
        if self.autopilot:
            self.autopilot.disable()
        self._place(init)
        self.trim = self._trim(init)
        if any(w != 0.0 for w in wind_ned_m_s):
            self._add_wind(wind_ned_m_s)
        if turbulence != "none":
            self._add_turbulence(turbulence, turbulence_seed)
        if self.autopilot:
            self.autopilot.engage(
                turn_mode=turn_mode, airspeed_hold=airspeed_hold, airspeed_m_s=init.airspeed_m_s, trim=self.trim
            )
        if self.guidance is not None:
            self.guidance.set_enabled(False, force=True)
        self._restart(t0_s=self.io.read(P.SIM_TIME))
        self.reset_time_s = time.perf_counter() - t0
        return self.state()

    def _place(self, init: AircraftInit) -> None:
        """The initial condition of ``init``: controls and trims zero, wings level, no sideslip or rotation."""
        lat, lon, h = self.frame.geodetic_from_ned(init.position_ned_m)
        for prop in (P.ELEVATOR_CMD, P.AILERON_CMD, P.RUDDER_CMD, P.PITCH_TRIM_CMD, P.ROLL_TRIM_CMD, P.YAW_TRIM_CMD):
            self.io.write(prop, 0.0)
        self.io.write(P.IC_TERRAIN, self.frame.origin.terrain_height_m)
        self.io.write(P.IC_LAT_GEOD, lat)
        self.io.write(P.IC_LON, lon)
        self.io.write(P.IC_H_SL, h)
        self.io.write(P.IC_PSI, init.heading_rad)
        self.io.write(P.IC_GAMMA, init.flight_path_rad)
        self.io.write(P.IC_VT, init.airspeed_m_s)
        for prop in (P.IC_PHI, P.IC_BETA, P.IC_P, P.IC_Q, P.IC_R):
            self.io.write(prop, 0.0)

    def _trim(self, init: AircraftInit) -> TrimPoint:
        """Run the initial condition, start the engines and trim (``AircraftDiverged`` if JSBSim's trim fails)."""
        with quiet_c_output() as log:
            self.fdm.run_ic()
            self.io.write(P.ENGINES_RUNNING, -1)
            try:
                self.fdm.do_trim(1)  # full trim: all six accelerations to zero at the IC's flight-path angle
                trimmed = True
            except RuntimeError:
                trimmed = False
        if not trimmed:
            raise AircraftDiverged(self.name, 0.0, f"trim failed at {init}:\n{''.join(log)}")
        read = self.io.read
        return TrimPoint(
            alpha_rad=read(P.ALPHA),
            pitch_rad=read(P.THETA),
            throttle_norm=read(P.THROTTLE_CMD),
            pitch_trim_norm=read(P.PITCH_TRIM_CMD),
            elevator_norm=read(P.ELEVATOR_CMD),
            aileron_norm=read(P.AILERON_CMD),
            rudder_norm=read(P.RUDDER_CMD),
            airspeed_m_s=read(P.AIRSPEED),
        )

    def _add_turbulence(self, level: str, seed: int) -> None:
        w20_m_s, severity = TURBULENCE_LEVELS[level]
        self.io.write(P.TURB_SEED, float(seed))
        self.io.write(P.TURB_TYPE, float(TURB_TYPE_MILSPEC))
        self.io.write(P.TURB_W20, w20_m_s)
        self.io.write(P.TURB_SEVERITY, float(severity))

    def _add_wind(self, wind_ned_m_s: tuple[float, float, float]) -> None:
        """After a calm-air trim: same attitude and air-relative velocity, ground velocity + wind, wind on."""
        io = self.io
        v_ned = [io.read(P.V_NORTH), io.read(P.V_EAST), io.read(P.V_DOWN)]
        io.write(P.IC_PHI, io.read(P.PHI))
        io.write(P.IC_THETA, io.read(P.THETA))
        io.write(P.IC_PSI, io.read(P.PSI))
        for prop, v, w in zip((P.IC_VN, P.IC_VE, P.IC_VD), v_ned, wind_ned_m_s, strict=True):
            io.write(prop, v + w)
        with quiet_c_output():
            self.fdm.run_ic()  # sets JSBSim's wind from its (zero) IC wind: the air mass is set after
        for prop, w in zip((P.WIND_NORTH, P.WIND_EAST, P.WIND_DOWN), wind_ned_m_s, strict=True):
            io.write(prop, w)
        self.fdm.suspend_integration()  # one step of zero length: air data (airspeed, alpha, beta) see the wind
        self.fdm.run()
        self.fdm.resume_integration()

    def hold_line(
        self,
        heading_rad: float,
        altitude_m: float,
        airspeed_m_s: float | None = None,
        through_ned_m: tuple[float, float, float] | None = None,
        flight_path_rad: float = 0.0,
    ) -> None:
        """Fly a straight level line along ``heading_rad`` at ``altitude_m`` above the origin, through
        ``through_ned_m`` (default: the current position), holding ``airspeed_m_s`` (default: trim), until
        ``command_rates`` is called."""
        speed = airspeed_m_s if airspeed_m_s is not None else (self.trim.airspeed_m_s if self.trim else 0.0)
        point = self.state().position_ned_m if through_ned_m is None else np.asarray(through_ned_m, dtype=float)
        line = Line(point.copy(), heading_rad, altitude_m, speed, flight_path_rad)
        if self.guidance is None or self._steps % GUIDANCE_STEPS:
            self._hold = make_line_hold(self.autopilot, self.io, self.trim, line)
            return
        # The RateLineHold law, flown by the XML system: written here for the first 0.1 s, then in JSBSim.
        follower = PathFollower(StraightPath((point[0], point[1], -altitude_m), heading_rad, flight_path_rad))
        self.autopilot.set_airspeed_hold(True, speed)
        self._hold = None
        self.autopilot.command_rates(*follower.command(self.state()))
        self.guidance.fly(follower, self._t0_s)

    def follow_path(
        self, follower: PathFollower, state_air: AircraftState, wind_ned_m_s=(0.0, 0.0, 0.0), frame_s: float = 0.1
    ) -> tuple[float, float]:
        """Path following for one frame of ``frame_s``: ``follower``'s rates from ``state_air`` (this frame's state,
        relative to the air mass moving at ``wind_ned_m_s``), held until the next call or ``command_rates``.

        On a model with the in-JSBSim line guidance and 0.1 s frames the law runs in JSBSim (it computed this
        frame's rates at this frame's step; they are returned), except on the first frame of a stretch of path
        following, which Python computes and writes as before. Otherwise the Python law is written each frame."""
        g = self.guidance
        if g is None or round(frame_s * self.rate_hz) != GUIDANCE_STEPS or self._steps % GUIDANCE_STEPS:
            rates = follower.command(state_air)
            self.command_rates(*rates)
            return rates
        if g.follower is not follower:
            g.fly(follower, self._t0_s, wind_ned_m_s, enabled=False)
        if not g.enabled:
            rates = follower.command(state_air)
            self._hold = None
            self._require_autopilot().command_rates(*rates)
            g.set_enabled(True)
            return rates
        return g.rates()

    def follow(self, hold: LineHold) -> None:
        """Fly under the caller's 10 Hz outer loop (``hold.update(state)``, e.g. a track follower) until
        ``command_rates`` or ``hold_line`` is called."""
        self._hold = hold

    def controls(self) -> dict[str, float]:
        """Surface positions (rad) and throttle (norm) under their log names (``P.SURFACE_POSITIONS``, in its order;
        every frame of a full log)."""
        return self._read_surfaces()._asdict()

    def set_turn_mode(self, mode: TurnMode) -> None:
        self._require_autopilot().set_turn_mode(mode)

    def set_airspeed_hold(self, enabled: bool, airspeed_m_s: float | None = None) -> None:
        self._require_autopilot().set_airspeed_hold(enabled, airspeed_m_s)

    # --- Vehicle protocol ---
    @property
    def time_s(self) -> float:
        """Seconds flown since the reset: the exact sum of the durations advanced (each a whole number of physics
        steps in an encounter; one that is not counts as the steps flown), so 400 frames of 0.1 s read 40.0."""
        _, inc, inc_float = self._run
        if inc_float is not None and self._clock_base == 0:
            return inc_float * self._run_n  # the exact product, correctly rounded: float(Fraction(d) * n)
        return float(self._clock_base + inc * self._run_n)

    def _clock_reset(self) -> None:
        # The clock is an exact sum kept as base + n * inc (the run of equal frames since the duration last changed),
        # so a frame costs an integer increment, not Fraction arithmetic.
        self._clock_base, self._run, self._run_n = 0, (0, Fraction(0), None), 0

    def _increment(self, duration_s: float) -> tuple[int, Fraction, float | None]:
        """(physics steps, exact clock increment, the increment as a float when it is exactly ``duration_s``)."""
        n_steps = max(0, round(duration_s * self.rate_hz))
        asked, flown = Fraction(duration_s), Fraction(n_steps) / Fraction(self.rate_hz)
        if abs(asked - flown) * Fraction(self.rate_hz) < Fraction(1, 10**6):
            return n_steps, asked, float(duration_s)
        return n_steps, flown, None

    def command_rates(self, pitch_rate_rad_s: float, yaw_rate_rad_s: float) -> None:
        """Body pitch-rate and yaw-rate command (rad/s), held until the next call; see docs/autopilot.md for the
        meaning in bank mode (pitch: flight-path rate; yaw: turn rate)."""
        if not (math.isfinite(pitch_rate_rad_s) and math.isfinite(yaw_rate_rad_s)):
            raise ValueError(f"non-finite rate command ({pitch_rate_rad_s}, {yaw_rate_rad_s}) for {self.name}")
        self._hold = None
        if self.guidance is not None:
            self.guidance.set_enabled(False)
        self._require_autopilot().command_rates(pitch_rate_rad_s, yaw_rate_rad_s)

    def advance(self, duration_s: float) -> AircraftState:
        """Fly ``duration_s`` (rounded to whole steps); the line hold, if any, updates at 10 Hz."""
        inc = self._increments.get(duration_s)
        if inc is None:
            inc = self._increments[duration_s] = self._increment(duration_s)
        n_steps, check_steps, hold_steps = inc[0], self._check_steps, self._hold_steps
        run = self.fdm.run
        sample = None  # the latest 10 Hz sample, if taken after the last step
        done = 0
        while done < n_steps:
            if self._hold is not None and self._steps % hold_steps == 0:
                if sample is None and self._end_steps == self._steps:  # nothing flown since the last frame's end
                    self._hold.update(self._end_state)
                else:
                    self._hold.update(self._state_from(sample or self._read_sample()))
            # stop at the next check (and line-hold update), both on whole multiples of their period
            chunk = min(check_steps - self._steps % check_steps, n_steps - done)
            if self._hold is not None:
                chunk = min(chunk, hold_steps - self._steps % hold_steps)
            for _ in range(chunk):
                run()
            done += chunk
            self._steps += chunk
            sample = None
            if self._steps % check_steps == 0 or done == n_steps:
                sample = self._read_sample()
                self._check(sample)
        if inc is self._run:
            self._run_n += 1
        else:  # the frame duration changed: the run so far goes into the base (kept an int 0 until then)
            if self._run_n:
                self._clock_base = self._run[1] * self._run_n + self._clock_base
            self._run, self._run_n = inc, 1
        self._end_state, self._end_steps = self._state_from(sample or self._read_sample()), self._steps
        return self._end_state

    def state(self) -> AircraftState:
        return self._state_from(self._read_sample())

    def _state_from(self, s: P.Sample) -> AircraftState:
        """The state of one sample: the position in the local frame, every vector a view of one array (cheaper than
        four arrays; twice a frame), the record built by ``frozen_record``."""
        n, e, d = self.frame.ned_tuple_from_ecef(s.ecef_x_m, s.ecef_y_m, s.ecef_z_m)
        vec = np.array(
            (
                n, e, d,
                s.v_north_m_s, s.v_east_m_s, s.v_down_m_s,
                s.u_m_s, s.v_m_s, s.w_m_s,
                s.p_rad_s, s.q_rad_s, s.r_rad_s,
            )
        )  # fmt: skip
        return frozen_record(
            AircraftState,
            {
                "t_s": s.sim_time_s - self._t0_s,
                "position_ned_m": vec[0:3],
                "velocity_ned_m_s": vec[3:6],
                "velocity_body_m_s": vec[6:9],
                "roll_rad": s.roll_rad,
                "pitch_rad": s.pitch_rad,
                "yaw_rad": s.yaw_rad,
                "body_rates_rad_s": vec[9:12],
                "airspeed_m_s": s.airspeed_m_s,
                "alpha_rad": s.alpha_rad,
                "beta_rad": s.beta_rad,
            },
        )

    # --- internals ---
    def _require_autopilot(self) -> RateAutopilot:
        if self.autopilot is None:
            raise SAAStudyError(f"model {self.model!r} has no rate autopilot; it can only hold a line (hold_line)")
        return self.autopilot

    def _check(self, s: P.Sample) -> None:
        """Raise ``AircraftDiverged`` for NaN, ground contact, runaway rates or sustained stall; count stall time."""
        lim = self.limits
        t_s = self._steps / self.rate_hz
        dt_s = t_s - self._last_check_s
        self._last_check_s = t_s
        if not math.isfinite(sum(s)):  # a NaN or inf anywhere survives the sum
            raise AircraftDiverged(self.name, t_s, "NaN in the JSBSim state")
        if s.h_agl_m < lim.min_agl_m:
            raise AircraftDiverged(
                self.name, t_s, f"ground contact: {s.h_agl_m:.1f} m above ground < {lim.min_agl_m} m"
            )
        p, q, r = s.p_rad_s, s.q_rad_s, s.r_rad_s
        if (
            abs(p) > lim.max_roll_rate_rad_s
            or abs(q) > lim.max_pitch_yaw_rate_rad_s
            or abs(r) > lim.max_pitch_yaw_rate_rad_s
        ):
            raise AircraftDiverged(self.name, t_s, f"body rates beyond limits: p q r = {p:.2f} {q:.2f} {r:.2f} rad/s")
        if abs(s.alpha_rad) > lim.alpha_stall_rad:
            self._stall_s += dt_s
        else:
            self._stall_s = 0.0
        if self._stall_s >= lim.stall_hold_s:
            raise AircraftDiverged(
                self.name, t_s, f"stall/spin: alpha {math.degrees(s.alpha_rad):.1f} deg for {self._stall_s:.1f} s"
            )
