"""The closed-loop encounter engine: two aircraft, the camera, ``saa_core``, the autopilot, and the log.

One loop iteration per camera frame (the SAA rate): read both states, take a frame, feed the detection and the
host's measured state to the supervisor, send the rate command (the SAA's when it is active, the path follower's
otherwise), then advance both aircraft by one frame. Physics runs inside ``Vehicle.advance`` (for JSBSim that is
JSBSim's own stepping at the physics rate, with the rate autopilot in its XML systems), so Python stays out of the
120 Hz loop.

Stress options (``docs/stress-options.md``), each off by default so that the paper's set-up flies exactly as before:
an intruder behaviour (``study.encounter.intruder``: its rate commands are sent every frame), a steady wind (both
aircraft
start with their airspeed and heading and drift with the air mass; the planned path, the intruder's line and the
return waypoint move with it, so the calm-air CPA geometry is kept), turbulence (JSBSim's, seeded from the run
seed), the avoidance logic (``saa_core.logic``), roll de-rotation of the SAA's inputs, a true-range oracle and (to the
oracle ceiling alone, ``saa_core.oracle``) the intruder's true relative state.
"""

from __future__ import annotations

import collections
import dataclasses
import enum
import itertools
import math
import operator
import time
from dataclasses import dataclass, field

import numpy as np

from saa_core.camera import PinholeCamera
from saa_core.conventions import bearing_from_body_xyz, body_xyz
from saa_core.derotation import LevelFrameView, derotate_roll
from saa_core.logic import make_logic as make_saa_logic
from saa_core.types import TrueTraffic
from study.encounter.intruder import Behaviour, IntruderGuidance, air_mass_state
from study.encounter.log import EncounterLog, signals
from study.encounter.logics import LogicFailed, PluginLogic, guarded, logic_class
from study.encounter.metrics import Metrics, compute_metrics
from study.encounter.scenario import Scenario, check_flyable
from study.errors import AircraftDiverged
from study.world.flight.aircraft import JSBSimAircraft
from study.world.flight.autopilot import TurnMode
from study.world.flight.geodesy import GeodeticOrigin
from study.world.flight.guidance import PathFollower, RouteFollower, StraightPath, WaypointPath
from study.world.flight.kinematic import KinematicAircraft
from study.world.flight.track_follower import TrackFollower
from study.world.flight.vehicle import AircraftInit, FlightModel, Vehicle
from study.world.sensing.camera_choice import make_sensor


class Outcome(enum.Enum):
    COMPLETED = "completed"  # flew the whole scenario, no NMAC
    NMAC = "nmac"  # came closer than 500 ft horizontally and 100 ft vertically
    DIVERGED = "diverged"  # an aircraft left its flyable state (typed error from the vehicle)


@dataclass
class EncounterResult:
    scenario: Scenario
    saa_enabled: bool
    outcome: Outcome
    log: EncounterLog
    metrics: Metrics
    error: str = ""
    failure: AircraftDiverged | None = None
    wall_time_s: float = 0.0
    extra: dict = field(default_factory=dict)


def planned_path(init: AircraftInit, saa, waypoints_ned_m=()) -> PathFollower | RouteFollower:
    """The pre-defined trajectory T(t): the straight line the aircraft starts on, flown by the path follower; or,
    with ``waypoints_ned_m``, the polyline from the start through them, flown segment by segment."""
    options = {
        "pitch_rate_limit_rad_s": saa.pitch_rate_limit_rad_s,
        "yaw_rate_limit_rad_s": saa.yaw_rate_limit_rad_s,
        "return_lookahead_m": saa.return_waypoint_m,
    }
    if len(waypoints_ned_m):
        return RouteFollower(WaypointPath([init.position_ned_m, *waypoints_ned_m]), **options)
    return PathFollower(StraightPath(init.position_ned_m, init.heading_rad, init.flight_path_rad), **options)


ROLE_INDEX = {"host": 0, "intruder": 1}


def turbulence_seed(seed: int, role: str) -> int:
    """JSBSim turbulence seed of one aircraft of a run: its own stream of the run seed (host and intruder differ)."""
    return int(np.random.SeedSequence([int(seed), ROLE_INDEX[role]]).generate_state(1)[0] % (2**31 - 1))


def make_vehicle(init: AircraftInit, scenario: Scenario, role: str, seed: int | None = None) -> Vehicle:
    """The aircraft the scenario asks for, placed and trimmed at ``init``: JSBSim 6-DOF or the kinematic reference.

    The atmosphere of the scenario (steady wind, turbulence) is set up here; ``seed`` (the run seed, default the
    scenario's) seeds the turbulence."""
    atmosphere = scenario.atmosphere
    if scenario.dynamics is FlightModel.KINEMATIC:
        if atmosphere.windy:
            return KinematicAircraft(init, name=role, wind_ned_m_s=atmosphere.wind_ned_m_s)
        return KinematicAircraft(init, name=role)

    origin = GeodeticOrigin(
        lat_rad=math.radians(scenario.origin_lat_deg),
        lon_rad=math.radians(scenario.origin_lon_deg),
        height_m=scenario.origin_height_m,
        terrain_height_m=scenario.origin_height_m,
    )
    # A fresh model per encounter: loading costs ~4 ms, about what a reset costs, and a reset model's trim depends
    # on what it flew before (mm-level differences), which would make a run depend on its worker's history.
    aircraft = JSBSimAircraft(init.aircraft, origin=origin, name=role, rate_hz=scenario.physics_rate_hz)
    turn_mode = scenario.turn_mode
    airspeed_hold = scenario.airspeed_hold if role == "host" else True
    if atmosphere.calm:
        aircraft.reset(init, turn_mode=turn_mode, airspeed_hold=airspeed_hold)
    else:  # steady wind and turbulence (seeded from the run seed, one stream per aircraft)
        aircraft.reset(
            init,
            turn_mode=turn_mode,
            airspeed_hold=airspeed_hold,
            wind_ned_m_s=atmosphere.wind_ned_m_s,
            turbulence=atmosphere.turbulence,
            turbulence_seed=turbulence_seed(scenario.seed if seed is None else seed, role),
        )
    return aircraft


def make_logic(scenario: Scenario, camera: PinholeCamera, options: dict | None = None):
    """The onboard avoidance logic by its ``saa_core.logic`` name ("envelope": the paper's supervisor, with the
    post-end reading of ``saa.after_end``; the baselines; the variants) or a user's plug-in class with its checked
    ``[logic]`` parameters. ``options`` go to the rule's constructor (a variant's parameters, e.g. when a study
    tunes them)."""
    options = {**scenario.logic_options, **(options or {})}
    try:
        logic = make_saa_logic(logic_class(scenario.logic), scenario.saa, camera, **options)
    except Exception as exc:
        if not isinstance(scenario.logic, PluginLogic):  # a shipped logic: this tool's bug, as it is
            raise
        raise LogicFailed(f"logic {scenario.logic.value!r} failed to start: {type(exc).__name__}: {exc}") from exc
    return guarded(scenario.logic, logic)


def fly_straight(vehicle: Vehicle, init: AircraftInit) -> None:
    """The intruder's behaviour "straight": hold the line it starts on (its own autopilot in JSBSim; zero rates,
    exactly straight, in the kinematic model)."""
    vehicle.hold_line(
        heading_rad=init.heading_rad,
        altitude_m=-init.position_ned_m[2],
        airspeed_m_s=init.airspeed_m_s,
        through_ned_m=init.position_ned_m,
        flight_path_rad=init.flight_path_rad,
    )


def run_encounter(
    scenario: Scenario,
    saa_enabled: bool | None = None,
    seed: int | None = None,
    intruder_track=None,
    metrics_only: bool = False,
    logic_options: dict | None = None,
) -> EncounterResult:
    """Fly one encounter closed loop. ``saa_enabled`` overrides the scenario; ``seed`` the scenario's seed.
    ``intruder_track``: a ``study.world.flight.track_follower.TimedTrack`` the (JSBSim GA) intruder follows instead of
    its
    behaviour (an MIT LL encounter, ``study.mc.encounter_set``). ``metrics_only``: log only the signals the metrics
    read (a Monte Carlo run; the metrics are the same, the log's other signals stay NaN / empty).
    ``logic_options``: the avoidance logic's constructor options (a variant's parameters, study.mc.variant_eval)."""
    saa_on = scenario.saa_enabled if saa_enabled is None else saa_enabled
    check_flyable(scenario)
    run_seed = scenario.seed if seed is None else seed
    started = time.perf_counter()
    # camera, onboard side, both aircraft, intruder law
    flight = _Flight(scenario, saa_on, run_seed, intruder_track, metrics_only, logic_options)
    outcome, error, failure = Outcome.COMPLETED, "", None
    try:
        flight.fly()
    except AircraftDiverged as exc:
        outcome, error, failure = Outcome.DIVERGED, str(exc), exc
    log = flight.recorder.finish(flight.path, flight.wind)
    m = compute_metrics(log, scenario.rejoin_tolerance_m)
    if outcome is Outcome.COMPLETED and m.nmac:
        outcome = Outcome.NMAC
    m.outcome = outcome.value
    return EncounterResult(
        scenario=scenario,
        saa_enabled=saa_on,
        outcome=outcome,
        log=log,
        metrics=m,
        error=error,
        failure=failure,
        wall_time_s=time.perf_counter() - started,
    )


class _Onboard:
    """The host's onboard side: the avoidance logic, fed the camera's bearing, the host's own state, the return
    waypoint and (range oracle) the true range; with roll compensation both are de-rotated into a level frame."""

    def __init__(self, scenario: Scenario, dt_s: float, logic_options: dict | None = None):
        # The supervisor's field of view is the nominal one in bearings; with a distorted lens the sensor's pinhole
        # K is narrower than the field the distorted image covers (see docs/sensor.md).
        camera = PinholeCamera() if scenario.sensor.distortion_enabled else scenario.sensor.camera()
        self.derotate = self.view = None
        if scenario.roll_compensation:
            self.derotate = derotate_roll
            self.view = LevelFrameView(camera)  # the body camera's view, asked with level-frame bearings
        self.logic = make_logic(scenario, self.view if self.view is not None else camera, logic_options)
        self.range_oracle = scenario.range_oracle
        # The intruder's true state goes only to a logic that declares it needs it (the oracle ceiling); every
        # other logic's call is the one it always was.
        self.needs_truth = getattr(self.logic, "needs_truth", False) is True
        self.dt_s = dt_s
        self.rolls: list[float] = []  # de-rotation: the host roll per frame, a late detection takes its capture roll

    def step(self, k: int, t: float, hs, ist, bearing, waypoint: np.ndarray):
        """One SAA update at frame ``k``: ``(command, bearing handed to the logic, range handed to it or None)``."""
        own = hs.own_state()
        if self.derotate is not None:
            self.rolls.append(hs.roll_rad)
            self.view.roll_rad = hs.roll_rad
            if bearing is not None and math.isfinite(bearing.azimuth_rad + bearing.elevation_rad):
                k_capture = min(k, max(0, round(bearing.t_s / self.dt_s)))
                at_capture = dataclasses.replace(own, roll_rad=self.rolls[k_capture])
                bearing = self.derotate(bearing, at_capture)[0]
            own = self.derotate(None, own)[1]
        range_m = float(np.linalg.norm(ist.position_ned_m - hs.position_ned_m)) if self.range_oracle else None
        if self.needs_truth:
            truth = TrueTraffic(
                tuple((ist.position_ned_m - hs.position_ned_m).tolist()),
                tuple((ist.velocity_ned_m_s - hs.velocity_ned_m_s).tolist()),
            )
            return self.logic.step(t, bearing, own, waypoint, range_m, truth=truth), bearing, range_m
        return self.logic.step(t, bearing, own, waypoint, range_m), bearing, range_m


AHEAD_FRAMES = 16  # frames of an independent intruder flown at once


def flown_ahead(vehicle: Vehicle, dt_s: float, n: int, chunk: int = AHEAD_FRAMES):
    """The states of ``n`` calls of ``vehicle.advance(dt_s)``, in order, the calls made ``chunk`` at a time (1: each
    when its state is asked for, as a frame-by-frame loop). Flown ahead, JSBSim steps one model for ``chunk`` frames
    without the frame's Python in between, which pushes its working set out of the caches every frame (measured:
    ~5-13 us less CPU per frame of paper-1-head-on, docs/speed.md step 14c). The vehicle sees the same calls in the
    same order, so it flies the same flight; an exception one of them raises is raised where that call's state
    would have been taken, after the states before it."""
    done = 0
    while done < n:
        batch, error = [], None
        try:
            for _ in range(min(chunk, n - done)):
                batch.append(vehicle.advance(dt_s))
        except Exception as exc:  # raised below, in its place
            error = exc
        done += len(batch)
        yield from batch
        if error is not None:
            raise error


class _Flight:
    """One encounter being flown: set up once, then ``fly`` runs the closed loop one camera frame at a time."""

    def __init__(
        self,
        scenario: Scenario,
        saa_on: bool,
        run_seed: int,
        intruder_track=None,
        metrics_only: bool = False,
        logic_options=None,
    ):
        self.scenario, self.saa_on = scenario, saa_on
        self.dt_s = 1.0 / scenario.sensor.frame_rate_hz
        self.n_frames = int(math.floor(scenario.duration_s / self.dt_s + 1e-9)) + 1
        self.sensor = make_sensor(scenario.sensor, np.random.default_rng(run_seed))
        self.onboard = _Onboard(scenario, self.dt_s, logic_options)
        self.path = planned_path(scenario.host, scenario.saa, scenario.host_waypoints_ned_m)
        self.host = make_vehicle(scenario.host, scenario, "host", run_seed)
        self.intruder = make_vehicle(scenario.intruder, scenario, "intruder", run_seed)
        self.windy = scenario.atmosphere.windy
        self.wind = np.asarray(scenario.atmosphere.wind_ned_m_s, dtype=float)
        self.guidance = None  # the intruder's own rate commands (a behaviour, or its line in moving air)
        if intruder_track is not None:  # a time-stamped track, flown by the GA model's own track follower
            self.intruder.follow(TrackFollower(self.intruder, intruder_track))
        else:
            fly_straight(self.intruder, scenario.intruder)
        if intruder_track is None and (scenario.intruder_behaviour is not Behaviour.STRAIGHT or self.windy):
            self.guidance = IntruderGuidance(
                scenario.intruder_behaviour,
                scenario.intruder_maneuver,
                scenario.intruder,
                bank_turns=scenario.turn_mode is TurnMode.BANK and scenario.dynamics is FlightModel.JSBSIM,
            )
        self.recorder = (_MetricsRecorder if metrics_only else _Recorder)(self.n_frames)

    def fly(self) -> None:
        """Every frame: sense, decide, command both aircraft, log, then advance both by one frame."""
        host, intruder, dt_s, frame = self.host, self.intruder, self.dt_s, self.frame
        hs, ist = host.state(), intruder.state()
        last = self.n_frames - 1
        # nothing the intruder flies depends on the host (no guidance): it is flown ahead; else frame by frame
        states = flown_ahead(intruder, dt_s, last, AHEAD_FRAMES if self.guidance is None else 1)
        for k in range(last):
            frame(k, hs, ist)
            hs, ist = host.advance(dt_s), next(states)
        if last >= 0:
            frame(last, hs, ist)

    def frame(self, k: int, hs, ist) -> None:
        sc, t = self.scenario, self.host.time_s  # the aircraft's clock: k frames of dt, summed exactly
        # The planned path and the intruder's line move with the air mass (nothing changes in calm air).
        hs_air = air_mass_state(hs, self.wind, t) if self.windy else hs
        # a waypoint host: the segment to fly (switching follows the host also while the SAA flies it)
        follower = self.path.active(hs_air) if isinstance(self.path, RouteFollower) else self.path
        det = self.sensor.frame(t, hs, ist.position_ned_m, sc.intruder_span_m)
        bearing = self.sensor.to_bearing(det) if det is not None else None
        cmd = range_m = None
        if self.saa_on:
            waypoint = self.path.return_waypoint(hs_air.position_ned_m)
            if self.windy:
                waypoint = waypoint + self.wind * t
            cmd, bearing, range_m = self.onboard.step(k, t, hs, ist, bearing, waypoint)
        if cmd is not None and cmd.active:
            flown = (cmd.pitch_rate_rad_s, cmd.yaw_rate_rad_s)
            self.host.command_rates(*flown)
        else:
            flown = self.host.follow_path(follower, hs_air, self.wind, self.dt_s)
        intruder_cmd = None
        if self.guidance is not None:
            ist_air = air_mass_state(ist, self.wind, t) if self.windy else ist
            intruder_cmd = self.guidance.command(t, ist_air, hs_air)
            self.intruder.command_rates(*intruder_cmd)
        self.recorder.add(k, t, hs, ist, det, cmd, flown, self.host)
        self.recorder.add_stress(k, bearing if self.saa_on else None, range_m, intruder_cmd)


_NAN = math.nan
_SIGNALS = signals()  # every per-frame signal of the log: shape, dtype, the value of a frame that logged none
_METRIC_SIGNALS = tuple(name for name, signal in _SIGNALS.items() if signal.metrics)
# the metrics-only recorder's bound appends, by signal name
_MetricAppends = collections.namedtuple("_MetricAppends", _METRIC_SIGNALS)
_NAN2 = (_NAN, _NAN)


def true_bearing(hs, intruder_position_ned_m) -> tuple[float, float]:
    """The intruder's azimuth and elevation in the host's body axes (every frame of a full log)."""
    return bearing_from_body_xyz(*body_xyz(hs, intruder_position_ned_m))


def column(rows: list, shape: tuple[int, ...], dtype: type) -> np.ndarray:
    """``np.array(rows, dtype=dtype).reshape(len(rows), *shape)``, the same values, built several times faster for
    vector rows: arrays joined by ``np.concatenate``, tuples flattened through ``np.fromiter`` (numpy's discovery
    of nested sequences costs ~0.15 us a row). Rows that do not add up to the shape take ``np.array``'s path and
    its error."""
    n = len(rows)
    if not shape or not n:
        return np.array(rows, dtype=dtype).reshape(n, *shape)
    if type(rows[0]) is np.ndarray:
        flat = np.concatenate(rows, dtype=dtype)
    else:
        flat = np.fromiter(itertools.chain.from_iterable(rows), dtype=dtype)
    if flat.size != n * math.prod(shape):
        return np.array(rows, dtype=dtype).reshape(n, *shape)
    return flat.reshape(n, *shape)


class _MetricsRecorder:
    """One row per frame appended to plain lists (cheaper than writing rows of preallocated arrays), turned into
    arrays at the end (an encounter may stop early). This one logs only what the metrics read (the log's signals
    marked ``metrics``; a Monte Carlo run); the other signals come out NaN / False / zero, the values of a frame that
    logs nothing."""

    SIGNALS = _METRIC_SIGNALS

    def __init__(self, n: int):
        self.n = 0
        self.rows: dict[str, list] = {name: [] for name in self.SIGNALS}
        self.mode: list[str] = []
        self.surfaces: dict[str, list[float]] = {}
        self._append = _MetricAppends(**{name: self.rows[name].append for name in _METRIC_SIGNALS})

    def add(self, k, t, hs, ist, det, cmd, flown, host) -> None:
        """The signals ``compute_metrics`` reads (and the mode sequence)."""
        a = self._append
        a.t_s(t)
        a.host_position_ned_m(hs.position_ned_m)
        a.intruder_position_ned_m(ist.position_ned_m)
        a.host_euler_rad((hs.roll_rad, hs.pitch_rad, hs.yaw_rad))
        a.host_rates_rad_s(hs.body_rates_rad_s)
        a.host_airspeed_m_s(hs.airspeed_m_s)
        a.host_beta_rad(hs.beta_rad)
        if det is not None:  # first_detection_s
            a.detection_px((det.u_px, det.v_px))
            a.detection_false(det.is_false_alarm)
        else:
            a.detection_px(_NAN2)
            a.detection_false(False)
        a.command_rad_s(flown)
        if cmd is not None:
            a.saa_active(cmd.active)
            a.saa_after_loss(cmd.returning_after_loss)
            self.mode.append(cmd.mode.name)
        else:
            a.saa_active(False)
            a.saa_after_loss(False)
            self.mode.append("OFF")
        self.n = k + 1

    def add_stress(self, k, bearing, range_m, intruder_cmd) -> None:
        """Nothing: the stress signals are in no metric."""

    def finish(self, path: PathFollower | RouteFollower, wind_ned_m_s: np.ndarray | None = None) -> EncounterLog:
        n = self.n
        route = path.path.points_ned_m.copy() if isinstance(path, RouteFollower) else None
        arrays = {}
        for name, signal in _SIGNALS.items():
            rows = self.rows.get(name)
            if rows is None:
                arrays[name] = np.full((n, *signal.shape), signal.fill, dtype=signal.dtype)
            else:
                arrays[name] = column(rows[:n], signal.shape, signal.dtype)
        return EncounterLog(
            **arrays,
            mode=self.mode[:n],
            wind_ned_m_s=np.zeros(3) if wind_ned_m_s is None else np.asarray(wind_ned_m_s, dtype=float),
            surfaces={key: np.asarray(v[:n]) for key, v in self.surfaces.items()},
            path_origin_ned_m=np.asarray(path.path.points_ned_m[0], dtype=float),
            path_direction_ned=np.asarray(path.path.points_ned_m[1] - path.path.points_ned_m[0], dtype=float),
            path_waypoints_ned_m=route,
        )


class _Recorder(_MetricsRecorder):
    """Every signal of the log: what a report, a re-fly or an export shows."""

    SIGNALS = tuple(_SIGNALS)

    def add(self, k, t, hs, ist, det, cmd, flown, host) -> None:
        super().add(k, t, hs, ist, det, cmd, flown, host)
        r = self.rows
        r["host_alpha_rad"].append(hs.alpha_rad)
        r["intruder_euler_rad"].append((ist.roll_rad, ist.pitch_rad, ist.yaw_rad))
        r["true_bearing_rad"].append(true_bearing(hs, ist.position_ned_m))
        if cmd is not None:
            for name, value_of in _FROM_COMMAND.items():
                r[name].append(value_of(cmd))
        else:
            for name, value in _NO_COMMAND.items():
                r[name].append(value)
        surfaces = self.surfaces
        for name, value in host.controls().items():
            column = surfaces.get(name)
            if column is None:
                column = surfaces[name] = [math.nan] * k
            column.append(value)

    def add_stress(self, k, bearing, range_m, intruder_cmd) -> None:
        r = self.rows
        r["saa_bearing_rad"].append(_NAN2 if bearing is None else (bearing.azimuth_rad, bearing.elevation_rad))
        r["oracle_range_m"].append(_NAN if range_m is None else range_m)
        r["intruder_command_rad_s"].append(_NAN2 if intruder_cmd is None else intruder_cmd)


# the full log's signals taken from the supervisor's command, and their values in a frame without one
_FROM_COMMAND = {
    "saa_command_rad_s": lambda cmd: (cmd.pitch_rate_rad_s, cmd.yaw_rate_rad_s),
    "envelope_centre_rad": operator.attrgetter("q"),
    "envelope_q_dot_rad_s": operator.attrgetter("q_dot"),
    "envelope_radius_rad": operator.attrgetter("radius_rad"),
    "envelope_a_rad": operator.attrgetter("a_rad"),
    "envelope_b_rad": operator.attrgetter("b_rad"),
    "envelope_ellipse": operator.attrgetter("ellipse_active"),
    "forward_in_envelope": operator.attrgetter("forward_in_envelope"),
    "nearest_point_rad": operator.attrgetter("q_n"),
    "de_dt_hat_rad_s": operator.attrgetter("de_dt_hat"),
}
_NO_COMMAND = {name: _SIGNALS[name].empty_row() for name in _FROM_COMMAND}
