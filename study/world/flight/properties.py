"""The one JSBSim property catalog: every property the project reads or writes, named once, with its unit.

JSBSim silently creates a new property when a misspelt name is written, so nothing outside this module spells a
property string, and ``verify`` checks on load that each property of a group exists in the model. ``read`` and
``write`` are the units boundary: values cross it in SI (m, m/s, rad, s); ``to_si`` multiplies JSBSim's value.
"""

from __future__ import annotations

import collections
import functools
import itertools
import linecache
from dataclasses import dataclass

from study.errors import PropertyCatalogError
from study.units import FT_M, KT_M_S

KTS_M_S = KT_M_S  # the catalog's spelling (study.world.flight.aircraft's turbulence levels)


@dataclass(frozen=True, eq=False)  # identity hash: cheap dict keys on the stepping path
class Prop:
    name: str  # JSBSim property path
    unit: str  # JSBSim's unit of the raw value
    to_si: float  # SI value = raw value * to_si
    writable: bool = False


def _r(name: str, unit: str, to_si: float = 1.0) -> Prop:
    return Prop(name, unit, to_si, writable=False)


def _w(name: str, unit: str, to_si: float = 1.0) -> Prop:
    return Prop(name, unit, to_si, writable=True)


# --- simulation ---
SIM_TIME = _r("simulation/sim-time-sec", "s")
SIM_DT = _r("simulation/dt", "s")

# --- position: ECEF feeds the local tangent plane exactly; AGL is the ground-contact check ---
ECEF_X = _r("position/ecef-x-ft", "ft", FT_M)
ECEF_Y = _r("position/ecef-y-ft", "ft", FT_M)
ECEF_Z = _r("position/ecef-z-ft", "ft", FT_M)
LAT_GEOD = _r("position/lat-geod-rad", "rad")
LON = _r("position/long-gc-rad", "rad")
ALT_GEOD = _r("position/geod-alt-ft", "ft", FT_M)
H_AGL = _r("position/h-agl-ft", "ft", FT_M)

# --- velocities (inertial, relative to the rotating earth), body rates, air data ---
V_NORTH = _r("velocities/v-north-fps", "ft/s", FT_M)
V_EAST = _r("velocities/v-east-fps", "ft/s", FT_M)
V_DOWN = _r("velocities/v-down-fps", "ft/s", FT_M)
U_BODY = _r("velocities/u-fps", "ft/s", FT_M)
V_BODY = _r("velocities/v-fps", "ft/s", FT_M)
W_BODY = _r("velocities/w-fps", "ft/s", FT_M)
P_RATE = _r("velocities/p-rad_sec", "rad/s")
Q_RATE = _r("velocities/q-rad_sec", "rad/s")
R_RATE = _r("velocities/r-rad_sec", "rad/s")
AIRSPEED = _r("velocities/vt-fps", "ft/s", FT_M)
ALPHA = _r("aero/alpha-rad", "rad")
BETA = _r("aero/beta-rad", "rad")
NY_PILOT = _r("accelerations/n-pilot-y-norm", "g")

# --- attitude (3-2-1 Euler angles w.r.t. the local NED at the aircraft) ---
PHI = _r("attitude/phi-rad", "rad")
THETA = _r("attitude/theta-rad", "rad")
PSI = _r("attitude/psi-rad", "rad")

# --- initial conditions ---
IC_LAT_GEOD = _w("ic/lat-geod-rad", "rad")
IC_LON = _w("ic/long-gc-rad", "rad")
IC_H_SL = _w("ic/h-sl-ft", "ft", FT_M)
IC_TERRAIN = _w("ic/terrain-elevation-ft", "ft", FT_M)
IC_PSI = _w("ic/psi-true-rad", "rad")
IC_GAMMA = _w("ic/gamma-rad", "rad")
IC_PHI = _w("ic/phi-rad", "rad")
IC_BETA = _w("ic/beta-rad", "rad")
IC_VT = _w("ic/vt-fps", "ft/s", FT_M)
IC_P = _w("ic/p-rad_sec", "rad/s")
IC_Q = _w("ic/q-rad_sec", "rad/s")
IC_R = _w("ic/r-rad_sec", "rad/s")
# re-initialisation in a steady wind (study.world.flight.aircraft.JSBSimAircraft.reset): attitude and ground velocity
IC_THETA = _w("ic/theta-rad", "rad")
IC_VN = _w("ic/vn-fps", "ft/s", FT_M)
IC_VE = _w("ic/ve-fps", "ft/s", FT_M)
IC_VD = _w("ic/vd-fps", "ft/s", FT_M)

# --- atmosphere: steady wind (air-mass velocity, NED, blowing towards) and JSBSim's own turbulence model ---
WIND_NORTH = _w("atmosphere/wind-north-fps", "ft/s", FT_M)
WIND_EAST = _w("atmosphere/wind-east-fps", "ft/s", FT_M)
WIND_DOWN = _w("atmosphere/wind-down-fps", "ft/s", FT_M)
TOTAL_WIND_NORTH = _r("atmosphere/total-wind-north-fps", "ft/s", FT_M)  # steady wind + gusts + turbulence
TOTAL_WIND_EAST = _r("atmosphere/total-wind-east-fps", "ft/s", FT_M)
TOTAL_WIND_DOWN = _r("atmosphere/total-wind-down-fps", "ft/s", FT_M)
TURB_TYPE = _w("atmosphere/turb-type", "0 none, 1 standard, 2 Culp, 3 Milspec (Dryden), 4 Tustin (Dryden)")
TURB_W20 = _w("atmosphere/turbulence/milspec/windspeed_at_20ft_AGL-fps", "ft/s", FT_M)  # MIL-F-8785C W20
TURB_SEVERITY = _w("atmosphere/turbulence/milspec/severity", "probability-of-exceedance index 0 (off) .. 7")
TURB_SEED = _w("atmosphere/randomseed", "integer seed of the turbulence generator")

# --- engine and controls (normalised, dimensionless) ---
ENGINES_RUNNING = _w("propulsion/set-running", "-1 = all engines")
THROTTLE_CMD = _w("fcs/throttle-cmd-norm", "norm [0, 1]")
ELEVATOR_CMD = _w("fcs/elevator-cmd-norm", "norm [-1, 1], + nose down")
AILERON_CMD = _w("fcs/aileron-cmd-norm", "norm [-1, 1]")
RUDDER_CMD = _w("fcs/rudder-cmd-norm", "norm [-1, 1]")
PITCH_TRIM_CMD = _w("fcs/pitch-trim-cmd-norm", "norm [-1, 1]")
ROLL_TRIM_CMD = _w("fcs/roll-trim-cmd-norm", "norm [-1, 1]")
YAW_TRIM_CMD = _w("fcs/yaw-trim-cmd-norm", "norm [-1, 1]")

# --- surface positions (logged by the encounter engine) ---
ELEVATOR_POS = _r("fcs/elevator-pos-rad", "rad")
AILERON_POS = _r("fcs/left-aileron-pos-rad", "rad")
RUDDER_POS = _r("fcs/rudder-pos-rad", "rad")
THROTTLE_POS = _r("fcs/throttle-pos-norm", "norm [0, 1]")
SURFACE_POSITIONS = {  # the log's name -> property (JSBSimAircraft.controls)
    "elevator_rad": ELEVATOR_POS,
    "aileron_rad": AILERON_POS,
    "rudder_rad": RUDDER_POS,
    "throttle_norm": THROTTLE_POS,
}
SURFACES = tuple(SURFACE_POSITIONS.values())

# --- the rate autopilot of aircraft/host_uav/Systems/rate_autopilot.xml (custom properties, already SI) ---
AP_ENABLED = _w("ap/enabled", "0 = off (outputs pass through, integrators reset), 1 = on")
AP_PITCH_RATE_CMD = _w("ap/pitch-rate-cmd-rad_sec", "rad/s")
AP_YAW_RATE_CMD = _w("ap/yaw-rate-cmd-rad_sec", "rad/s")
AP_TURN_MODE = _w("ap/turn-mode", "0 = skid, 1 = bank")
AP_AIRSPEED_HOLD = _w("ap/airspeed-hold-enabled", "0 = throttle fixed at trim, 1 = hold airspeed")
AP_AIRSPEED_CMD = _w("ap/airspeed-cmd-m_sec", "m/s")
AP_THROTTLE_TRIM = _w("ap/throttle-trim-norm", "norm [0, 1]")
AP_ELEVATOR_TRIM = _w("ap/elevator-trim-norm", "norm [-1, 1]")
AP_AILERON_TRIM = _w("ap/aileron-trim-norm", "norm [-1, 1]")
AP_RUDDER_TRIM = _w("ap/rudder-trim-norm", "norm [-1, 1]")
AP_BANK_CMD = _r("ap/bank-cmd-rad", "rad")

# --- the rate autopilot's gain schedule (docs/autopilot.md, "Gain schedule"); read-only, for logs ---
AP_GAIN_SCHEDULE = _r("ap/gain-schedule", "qbar_ref / qbar, clipped to [0.3, 2.5] (multiplies the surface PI inputs)")
AUTOPILOT_SCHEDULE = (AP_GAIN_SCHEDULE,)

# --- straight-line guidance in JSBSim (aircraft/host_uav/Systems/line_guidance.xml); SI values ---
GUIDE_ENABLED = _w("guide/enabled", "0 = off (the autopilot keeps Python's rate commands), 1 = fly the line")
GUIDE_T0 = _w("guide/t0-sec", "s (sim time of the encounter's t = 0, for the air-mass drift)")
GUIDE_RNE = tuple(_w(f"guide/rne-{i}{j}", "-") for i in range(3) for j in range(3))  # R_ne, row-major
GUIDE_ECEF0 = tuple(_w(f"guide/ecef0-{axis}-m", "m") for axis in "xyz")
GUIDE_POINT = tuple(_w(f"guide/point-{axis}-m", "m") for axis in "ned")
GUIDE_DIR = tuple(_w(f"guide/dir-{axis}", "unit vector, NED") for axis in "ned")
GUIDE_WIND = tuple(_w(f"guide/wind-{axis}-m_sec", "m/s") for axis in "ned")
GUIDE_LOOKAHEAD = _w("guide/lookahead-sec", "s")
GUIDE_MIN_LOOKAHEAD = _w("guide/min-lookahead-m", "m")
GUIDE_COURSE_GAIN = _w("guide/course-gain-1_sec", "1/s")
GUIDE_FLIGHT_PATH_GAIN = _w("guide/flight-path-gain-1_sec", "1/s")
GUIDE_PITCH_LIMIT = _w("guide/pitch-rate-limit-rad_sec", "rad/s")
GUIDE_YAW_LIMIT = _w("guide/yaw-rate-limit-rad_sec", "rad/s")
GUIDE_PITCH_RATE = _r("guide/pitch-rate-cmd-rad_sec", "rad/s")  # the law's output (before the enable switch)
GUIDE_YAW_RATE = _r("guide/yaw-rate-cmd-rad_sec", "rad/s")
GUIDANCE = (
    GUIDE_ENABLED, GUIDE_T0, *GUIDE_RNE, *GUIDE_ECEF0, *GUIDE_POINT, *GUIDE_DIR, *GUIDE_WIND, GUIDE_LOOKAHEAD,
    GUIDE_MIN_LOOKAHEAD, GUIDE_COURSE_GAIN, GUIDE_FLIGHT_PATH_GAIN, GUIDE_PITCH_LIMIT, GUIDE_YAW_LIMIT,
    GUIDE_PITCH_RATE, GUIDE_YAW_RATE,
)  # fmt: skip

# --- the state sample of study.world.flight.aircraft (field -> property, SI after the read): one read per 10 Hz
# check serves the AircraftState and the divergence check ---
SAMPLE = {
    "sim_time_s": SIM_TIME,
    "ecef_x_m": ECEF_X,
    "ecef_y_m": ECEF_Y,
    "ecef_z_m": ECEF_Z,
    "v_north_m_s": V_NORTH,
    "v_east_m_s": V_EAST,
    "v_down_m_s": V_DOWN,
    "u_m_s": U_BODY,
    "v_m_s": V_BODY,
    "w_m_s": W_BODY,
    "roll_rad": PHI,
    "pitch_rad": THETA,
    "yaw_rad": PSI,
    "p_rad_s": P_RATE,
    "q_rad_s": Q_RATE,
    "r_rad_s": R_RATE,
    "airspeed_m_s": AIRSPEED,
    "alpha_rad": ALPHA,
    "beta_rad": BETA,
    "h_agl_m": H_AGL,
}

# Groups verified on load: every model must have CORE; models flown by the rate autopilot also AUTOPILOT.
CORE = (
    SIM_TIME, SIM_DT, ECEF_X, ECEF_Y, ECEF_Z, LAT_GEOD, LON, ALT_GEOD, H_AGL,
    V_NORTH, V_EAST, V_DOWN, U_BODY, V_BODY, W_BODY, P_RATE, Q_RATE, R_RATE, AIRSPEED, ALPHA, BETA, NY_PILOT,
    PHI, THETA, PSI,
    IC_LAT_GEOD, IC_LON, IC_H_SL, IC_TERRAIN, IC_PSI, IC_GAMMA, IC_PHI, IC_BETA, IC_VT, IC_P, IC_Q, IC_R,
    ENGINES_RUNNING, THROTTLE_CMD, ELEVATOR_CMD, AILERON_CMD, RUDDER_CMD, PITCH_TRIM_CMD, ROLL_TRIM_CMD, YAW_TRIM_CMD,
    *SURFACES,
    IC_THETA, IC_VN, IC_VE, IC_VD,
    WIND_NORTH, WIND_EAST, WIND_DOWN, TOTAL_WIND_NORTH, TOTAL_WIND_EAST, TOTAL_WIND_DOWN,
    TURB_TYPE, TURB_W20, TURB_SEVERITY, TURB_SEED,
)  # fmt: skip
AUTOPILOT = (
    AP_ENABLED, AP_PITCH_RATE_CMD, AP_YAW_RATE_CMD, AP_TURN_MODE, AP_AIRSPEED_HOLD, AP_AIRSPEED_CMD, AP_THROTTLE_TRIM,
    AP_ELEVATOR_TRIM, AP_AILERON_TRIM, AP_RUDDER_TRIM, AP_BANK_CMD,
)  # fmt: skip


def verify(fdm, props: tuple[Prop, ...], model: str) -> None:
    """Raise ``PropertyCatalogError`` naming every property of ``props`` that ``model`` does not have."""
    manager = fdm.get_property_manager()
    missing = [p.name for p in props if not manager.hasNode(p.name)]
    if missing:
        raise PropertyCatalogError(f"model {model!r} lacks JSBSim properties: {', '.join(missing)}")


def has_all(fdm, props: tuple[Prop, ...]) -> bool:
    manager = fdm.get_property_manager()
    return all(manager.hasNode(p.name) for p in props)


def read(fdm, prop: Prop) -> float:
    """The property's value in SI."""
    return fdm[prop.name] * prop.to_si


def write(fdm, prop: Prop, value_si: float) -> None:
    """Set the property from an SI value."""
    if not prop.writable:
        raise PropertyCatalogError(f"{prop.name} is read-only in the catalog")
    fdm[prop.name] = value_si / prop.to_si


class PropertyIO:
    """``read``/``write`` through property nodes bound once (several times faster than by name)."""

    def __init__(self, fdm, props: tuple[Prop, ...]):
        manager = fdm.get_property_manager()
        self._nodes = {p: manager.get_node(p.name) for p in props}

    def read(self, prop: Prop) -> float:
        return self._nodes[prop].get_double_value() * prop.to_si

    def write(self, prop: Prop, value_si: float) -> None:
        if not prop.writable:
            raise PropertyCatalogError(f"{prop.name} is read-only in the catalog")
        self._nodes[prop].set_double_value(value_si / prop.to_si)

    def reader(self, record: type):
        """A function returning one ``record`` (a ``record_type``) of its properties' SI values (the hot path: one
        call per sample)."""
        props = tuple(record.properties.values())
        return make_reader(record, [self._nodes[p].get_double_value for p in props], [p.to_si for p in props])


def record_type(name: str, fields: dict[str, Prop]) -> type:
    """A ``NamedTuple`` class of one read of ``fields`` (field -> property), the map kept as its ``properties``."""
    cls = collections.namedtuple(name, tuple(fields), module=__name__)
    cls.properties = dict(fields)
    return cls


def make_reader(record: type, getters, factors):
    """``lambda: record._make(get() * k for get, k in zip(getters, factors))`` (``record`` a ``NamedTuple`` class),
    generated as one tuple display over closure variables, without the factor where it is 1.0 (``x * 1.0`` is
    ``x``, NaN and -0.0 included): about half the cost of the comprehension, which pays a loop and a tuple unpacking
    per property."""
    n = len(getters)
    if len(factors) != n or len(record._fields) != n:
        raise ValueError(f"{n} getters, {len(factors)} unit factors and {len(record._fields)} fields of {record}")
    bind = _binder(record, tuple(float(k) == 1.0 for k in factors))
    return bind(tuple.__new__, record, *getters, *(float(k) for k in factors))


@functools.lru_cache(maxsize=64)
def _binder(record: type, unit_factor: tuple[bool, ...]):
    """The generated ``bind(new, record, g0.., k0..) -> read`` of one record type, compiled once; its source is
    registered with ``linecache`` under its own file name, so tracebacks and pdb show it (as attrs does)."""
    terms = "".join(
        f"            g{i}(),  # {name}\n" if one else f"            g{i}() * k{i},  # {name}\n"
        for i, (name, one) in enumerate(zip(record._fields, unit_factor, strict=True))
    )
    params = ", ".join([f"g{i}" for i in range(len(unit_factor))] + [f"k{i}" for i in range(len(unit_factor))])
    source = (
        f"def bind(new, record, {params}):\n"
        f"    def read_{record.__name__}():\n"
        f"        return new(record, (\n{terms}        ))\n"
        f"\n"
        f"    return read_{record.__name__}\n"
    )
    filename = f"<generated reader of {record.__module__}.{record.__qualname__} {next(_READER_IDS)}>"
    linecache.cache[filename] = (len(source), None, source.splitlines(keepends=True), filename)
    namespace: dict = {}
    exec(compile(source, filename, "exec"), namespace)  # the names are our own
    return namespace["bind"]


_READER_IDS = itertools.count()


Sample = record_type("Sample", SAMPLE)
SurfacePositions = record_type("SurfacePositions", SURFACE_POSITIONS)
