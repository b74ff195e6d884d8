"""JSBSimAircraft: catalog, quiet loading, local-frame conversion, trimmed flight and divergence, on real flights."""

from __future__ import annotations

import math

import numpy as np
import pytest

from study.errors import AircraftDiverged, PropertyCatalogError, SAAStudyError
from study.world.flight import properties as P
from study.world.flight.aircraft import DivergenceLimits, JSBSimAircraft
from study.world.flight.geodesy import GeodeticOrigin, LocalFrame
from study.world.flight.vehicle import AircraftInit

V_HOST_M_S = 20.0  # the paper's host speed
ALT_M = 500.0
# host_uav's published numbers (aircraft/host_uav/host_uav.xml header): mass, wing area, attached lift curve,
# elevator lift and the elevator's full deflection (norm 1 = 30 deg)
HOST_MASS_KG, HOST_WING_M2, HOST_CL0, HOST_CL_ALPHA = 11.0, 0.55, 0.23, 5.61
HOST_CL_DE, HOST_ELEVATOR_MAX_RAD = 0.13, math.radians(30.0)
WGS84_A_M, WGS84_E2 = 6378137.0, 6.69437999014e-3


def host_init(**kw) -> AircraftInit:
    args = dict(aircraft="host_uav", position_ned_m=(0.0, 0.0, -ALT_M), heading_rad=0.0, flight_path_rad=0.0,
                airspeed_m_s=V_HOST_M_S)  # fmt: skip
    args.update(kw)
    return AircraftInit(**args)


@pytest.fixture(scope="module")
def host() -> JSBSimAircraft:
    return JSBSimAircraft("host_uav")


def fly(ac: JSBSimAircraft, seconds: float, dt: float = 0.1):
    return [ac.advance(dt) for _ in range(round(seconds / dt))]


# --- catalog ---
def test_catalog_rejects_a_property_the_model_lacks(host):
    typo = P.Prop("velocities/vt-fpz", "ft/s", P.FT_M)
    with pytest.raises(PropertyCatalogError, match="vt-fpz"):
        P.verify(host.fdm, (P.AIRSPEED, typo), "host_uav")


def test_catalog_converts_to_jsbsim_units_once(host):
    P.write(host.fdm, P.IC_VT, 25.0)
    assert host.fdm.get_property_value(P.IC_VT.name) == pytest.approx(25.0 / 0.3048)
    assert P.read(host.fdm, P.IC_VT) == pytest.approx(25.0)
    with pytest.raises(PropertyCatalogError):
        P.write(host.fdm, P.AIRSPEED, 1.0)  # read-only in the catalog


def test_c172p_lacks_the_autopilot_and_says_so():
    ac = JSBSimAircraft("c172p")
    assert ac.autopilot is None
    with pytest.raises(PropertyCatalogError, match="ap/pitch-rate-cmd-rad_sec"):
        P.verify(ac.fdm, P.AUTOPILOT, "c172p")
    ac.reset(AircraftInit("c172p", (0.0, 0.0, -ALT_M), 0.0, 0.0, 50.0))
    with pytest.raises(SAAStudyError, match="no rate autopilot"):
        ac.command_rates(0.0, 0.1)


# --- quiet ---
def test_loading_and_flying_print_nothing(capfd):
    ac = JSBSimAircraft("c172p")
    ac.reset(AircraftInit("c172p", (0.0, 0.0, -ALT_M), 0.0, 0.0, 50.0))
    ac.hold_line(0.0, ALT_M, 50.0)
    fly(ac, 2.0)
    out, err = capfd.readouterr()
    assert out == "" and err == ""


# --- local frame ---
def test_ned_geodetic_round_trip_and_independent_geometry():
    origin = GeodeticOrigin()
    frame = LocalFrame(origin)
    rng = np.random.default_rng(7)
    for ned in rng.uniform(-10_000, 10_000, size=(20, 3)):
        lat, lon, h = frame.geodetic_from_ned(ned)
        assert np.allclose(frame.ned_from_geodetic(lat, lon, h), ned, atol=1e-6)
    # 1 km north at the origin's height: latitude grows by 1000 / (M + h), M the meridian radius of curvature
    s2 = math.sin(origin.lat_rad) ** 2
    m = WGS84_A_M * (1 - WGS84_E2) / (1 - WGS84_E2 * s2) ** 1.5
    lat, lon, _ = frame.geodetic_from_ned((1000.0, 0.0, 0.0))
    assert lat - origin.lat_rad == pytest.approx(1000.0 / (m + origin.height_m), rel=1e-6)
    assert lon == pytest.approx(origin.lon_rad, abs=1e-12)
    # the tangent plane falls away from the ellipsoid: 10 km east at the origin's height is d^2 / (2 N) below
    n = WGS84_A_M / math.sqrt(1 - WGS84_E2 * s2)
    p = frame.ned_from_geodetic(*frame.geodetic_from_ned((0.0, 10_000.0, 0.0))[:2], origin.height_m)
    assert p[2] == pytest.approx(10_000.0**2 / (2 * (n + origin.height_m)), rel=0.01)


def test_placement_matches_jsbsim_geodetic_position(host):
    s = host.reset(host_init(position_ned_m=(1000.0, -2000.0, -ALT_M), heading_rad=math.radians(60)))
    assert np.allclose(s.position_ned_m, (1000.0, -2000.0, -ALT_M), atol=0.02)
    lat, lon, h = host.frame.geodetic_from_ned((1000.0, -2000.0, -ALT_M))
    assert P.read(host.fdm, P.LAT_GEOD) == pytest.approx(lat, abs=1e-9)
    assert P.read(host.fdm, P.LON) == pytest.approx(lon, abs=1e-9)
    assert s.yaw_rad == pytest.approx(math.radians(60), abs=1e-6)
    assert s.airspeed_m_s == pytest.approx(V_HOST_M_S, abs=1e-6)


def test_position_change_is_velocity_times_time(host):
    host.reset(host_init(heading_rad=math.radians(135)))
    states = [host.state(), *fly(host, 10.0)]
    p = np.array([s.position_ned_m for s in states])
    v = np.array([s.velocity_ned_m_s for s in states])
    integral = np.sum((v[1:] + v[:-1]) / 2, axis=0) * 0.1  # trapezoid over the 10 Hz samples
    assert np.allclose(p[-1] - p[0], integral, atol=0.05)
    assert np.linalg.norm(p[-1] - p[0]) == pytest.approx(V_HOST_M_S * 10.0, rel=0.01)  # calm air, level flight
    # body velocity is the NED velocity rotated by the Euler angles (conventions.rotation_body_from_ned)
    from saa_core.conventions import rotation_body_from_ned

    s = states[-1]
    assert np.allclose(rotation_body_from_ned(s.roll_rad, s.pitch_rad, s.yaw_rad) @ s.velocity_ned_m_s,
                       s.velocity_body_m_s, atol=1e-6)  # fmt: skip


# --- trimmed flight ---
def test_trim_balances_lift_and_weight(host):
    host.reset(host_init())
    trim = host.trim
    rho = 1.0581  # ISA at 1500 m (origin 1000 m + 500 m), kg/m^3
    elevator_rad = (trim.elevator_norm + trim.pitch_trim_norm) * HOST_ELEVATOR_MAX_RAD  # host FCS sums the two
    cl = HOST_CL0 + HOST_CL_ALPHA * trim.alpha_rad + HOST_CL_DE * elevator_rad
    lift_n = 0.5 * rho * V_HOST_M_S**2 * HOST_WING_M2 * cl
    assert lift_n == pytest.approx(HOST_MASS_KG * 9.80665, rel=0.015)  # thrust carries ~T sin(alpha) < 1 %
    assert 0.0 < trim.throttle_norm < 1.0
    assert trim.pitch_rad == pytest.approx(trim.alpha_rad, abs=1e-6)  # level flight: theta = alpha


def test_trimmed_host_flies_straight_and_level_for_60_s(host):
    host.reset(host_init(heading_rad=math.radians(30)))
    host.command_rates(0.0, 0.0)
    states = fly(host, 60.0)
    alt = np.array([s.altitude_m for s in states])
    spd = np.array([s.airspeed_m_s for s in states])
    hdg = np.array([math.remainder(s.yaw_rad - math.radians(30), 2 * math.pi) for s in states])
    assert np.all(np.abs(alt - ALT_M) < 3.0)
    assert np.all(np.abs(spd - V_HOST_M_S) < 0.5)
    assert np.all(np.abs(np.degrees(hdg)) < 1.0)


def test_reset_reuses_the_model_and_repeats_the_flight(host):
    finals = []
    for _ in range(2):
        host.reset(host_init())
        host.command_rates(0.05, 0.05)
        finals.append(fly(host, 5.0)[-1])
    assert finals[0].t_s == pytest.approx(5.0)
    assert np.array_equal(finals[0].position_ned_m, finals[1].position_ned_m)
    assert host.load_time_s > 0 and host.reset_time_s > 0


# --- errors ---
def test_nan_command_raises_value_error(host):
    host.reset(host_init())
    with pytest.raises(ValueError):
        host.command_rates(float("nan"), 0.0)
    with pytest.raises(ValueError):
        host.command_rates(0.0, float("inf"))


def test_ground_contact_raises_aircraft_diverged():
    ac = JSBSimAircraft("c172p", name="c172-dive")
    ac.reset(AircraftInit("c172p", (0.0, 0.0, -200.0), 0.0, 0.0, 50.0))  # origin 1000 m above flat terrain
    P.write(ac.fdm, P.ELEVATOR_CMD, 0.5)  # nose down, no autopilot
    with pytest.raises(AircraftDiverged, match="ground contact") as info:
        fly(ac, 60.0)
    assert isinstance(info.value, SAAStudyError)
    assert info.value.aircraft_name == "c172-dive" and 0.0 < info.value.t_s < 60.0


def test_nan_state_raises_aircraft_diverged_not_nan():
    ac = JSBSimAircraft("c172p")
    ac.reset(AircraftInit("c172p", (0.0, 0.0, -ALT_M), 0.0, 0.0, 50.0))
    P.write(ac.fdm, P.ELEVATOR_CMD, float("nan"))
    with pytest.raises(AircraftDiverged, match="NaN"):
        fly(ac, 5.0)


def test_sustained_stall_raises_aircraft_diverged():
    # a low stall threshold makes the stall detector testable on this very stable airframe
    ac = JSBSimAircraft("host_uav", limits=DivergenceLimits(alpha_stall_rad=math.radians(6.0), stall_hold_s=1.0))
    ac.reset(host_init())
    ac.autopilot.disable()  # the autopilot now passes the elevator command through: pull full nose-up
    P.write(ac.fdm, P.ELEVATOR_CMD, -1.0 - ac.trim.pitch_trim_norm)
    with pytest.raises(AircraftDiverged, match="stall") as info:
        fly(ac, 10.0)
    assert info.value.t_s >= 1.0


def test_clock_is_the_exact_sum_of_the_frames_flown(host):
    """time_s against an independent exact sum (Fractions): equal frames, a change of frame duration, and a
    duration that is no whole number of steps (counted as the steps flown)."""
    from fractions import Fraction

    host.reset(host_init())
    exact = Fraction(0)
    for dt, n in ((0.1, 7), (0.05, 3), (0.1, 4), (0.013, 2), (0.1, 3)):
        for _ in range(n):
            host.advance(dt)
            steps = round(dt * host.rate_hz)
            exact += (
                Fraction(dt)
                if abs(Fraction(dt) * host.rate_hz - steps) < Fraction(1, 10**6)
                else Fraction(steps, round(host.rate_hz))
            )
            assert host.time_s == float(exact)
    host.reset(host_init())
    for _ in range(400):
        host.advance(0.1)
    assert host.time_s == 40.0  # 400 frames of 0.1 s, not 400 float additions (39.99999999999...)


# --- the per-sample reads (property nodes bound once) against JSBSim's by-name reads ---
def test_bound_property_reads_equal_jsbsim_by_name_reads_bit_for_bit(host):
    host.reset(host_init())
    host.command_rates(0.05, -0.1)  # a manoeuvre: every sampled value and surface moves
    fly(host, 2.0)
    sample = host.io.reader(P.Sample)()
    assert type(sample) is P.Sample and sample._fields == tuple(P.SAMPLE)
    for name, prop in P.SAMPLE.items():
        assert getattr(sample, name).hex() == (host.fdm.get_property_value(prop.name) * prop.to_si).hex(), name
    controls = host.controls()
    assert list(controls) == list(P.SURFACE_POSITIONS)
    assert [controls[n].hex() for n in controls] == [P.read(host.fdm, p).hex() for p in P.SURFACE_POSITIONS.values()]


def test_generated_sample_reader_shows_its_source_in_tracebacks():
    import linecache
    import traceback

    def broken():
        raise ZeroDivisionError("a failing JSBSim read")

    getters = [lambda: 1.0] * (len(P.SAMPLE) - 1) + [broken]
    read = P.make_reader(P.Sample, getters, [prop.to_si for prop in P.SAMPLE.values()])
    with pytest.raises(ZeroDivisionError) as info:
        read()
    frame = traceback.extract_tb(info.value.__traceback__)[-2]  # the generated reader, below broken()
    assert frame.filename.startswith("<generated reader of study.world.flight.properties.Sample")
    assert frame.line == "g19() * k19,  # h_agl_m" == linecache.getline(frame.filename, frame.lineno).strip()


def test_a_frame_flown_at_once_equals_the_same_steps_flown_in_halves():
    # advance(0.1) takes the encounter's one-check-per-frame path; two advance(0.05) take the general loop. Fresh
    # models: a reset one is not bit-identical to a fresh one (docs/autopilot.md).
    init = host_init()
    whole, halves = [], []
    for frames, dt in ((whole, 0.1), (halves, 0.05)):
        host = JSBSimAircraft("host_uav")
        host.reset(init)
        host.command_rates(0.05, -0.1)
        for k in range(20):
            st = host.advance(dt)
            if dt == 0.1 or k % 2:
                frames.append(
                    np.concatenate(
                        [
                            st.position_ned_m,
                            st.velocity_body_m_s,
                            st.body_rates_rad_s,
                            [st.roll_rad, st.pitch_rad, st.yaw_rad, st.airspeed_m_s],
                        ]
                    )
                )
    assert np.array_equal(np.array(whole[:10]), np.array(halves))
