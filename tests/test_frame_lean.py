"""The world's per-frame forms (docs/speed.md, step 14): the generated sample reader, the state and the checks read
from it, the log's columns and metrics, the intruder flown ahead; bit for bit where they replaced other code."""

from __future__ import annotations

import collections
import itertools
import math

import numpy as np
import pytest

from saa_core.types import OwnState, field_names
from study.encounter.engine import column
from study.encounter.metrics import avoidance_intervals, count_mode_switches, cylinder_violated
from study.errors import AircraftDiverged
from study.units import FT_M
from study.world.flight import properties as P
from study.world.flight.aircraft import DivergenceLimits, JSBSimAircraft
from study.world.flight.properties import make_reader
from study.world.flight.state import AircraftState
from study.world.flight.vehicle import AircraftInit

_SPECIALS = (math.nan, math.inf, -math.inf, -0.0, 0.0, 5e-324, 1e308)


def _same(a, b) -> bool:
    """Bit-identical values: floats by their hex form (NaN too), arrays by dtype, shape and bytes."""
    if isinstance(a, np.ndarray):
        return type(b) is np.ndarray and a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes()
    if isinstance(a, float):
        return type(b) is float and (a.hex() == b.hex() or (math.isnan(a) and math.isnan(b)))
    return type(a) is type(b) and a == b


def test_generated_reader_equals_the_comprehension_it_replaces():
    rng = np.random.default_rng(11)
    for n in (0, 1, 4, 20, 33):
        record = collections.namedtuple(f"Record{n}", [f"f{i}" for i in range(n)])
        for _ in range(50):
            values = [float(x) for x in rng.normal(0.0, 10.0 ** rng.integers(-3, 8), n)]
            for i in rng.integers(0, max(n, 1), n // 4):
                values[i] = _SPECIALS[rng.integers(len(_SPECIALS))]
            factors = [float(rng.choice([1.0, FT_M, 0.5144444, -2.0, 1e-300])) for _ in range(n)]
            getters = [(lambda v=v: v) for v in values]
            want = record._make(get() * k for get, k in zip(getters, factors, strict=True))
            got = make_reader(record, getters, factors)()
            assert type(got) is record and len(got) == n and all(_same(a, b) for a, b in zip(want, got, strict=True))
    with pytest.raises(ValueError, match="unit factors"):
        make_reader(collections.namedtuple("One", "x"), [lambda: 1.0], [])


def test_rates_beyond_their_limits_raise_aircraft_diverged():
    ac = JSBSimAircraft("host_uav", limits=DivergenceLimits(max_pitch_yaw_rate_rad_s=0.05))
    ac.reset(AircraftInit("host_uav", (0.0, 0.0, -500.0), 0.0, 0.0, 20.0))
    for _ in range(10):
        ac.advance(0.1)  # 0.04 rad/s is inside the limit
    ac.command_rates(0.0, 0.04)
    for _ in range(30):
        ac.advance(0.1)
    ac.command_rates(0.0, 0.2)
    with pytest.raises(AircraftDiverged, match="body rates beyond limits") as info:
        for _ in range(30):
            ac.advance(0.1)
    assert 4.0 < info.value.t_s < 5.0  # within the 10 Hz checks after the step at 4.0 s (settling < 0.3 s)


def test_state_is_the_jsbsim_state_in_the_local_frame():
    ac = JSBSimAircraft("host_uav")
    ac.reset(AircraftInit("host_uav", (100.0, -40.0, -500.0), 0.3, 0.0, 20.0))
    ac.command_rates(0.05, -0.1)  # a manoeuvre: every value moves
    for _ in range(25):
        st = ac.advance(0.1)

    def si(prop) -> float:
        return ac.fdm.get_property_value(prop.name) * prop.to_si

    ecef = np.array([si(P.ECEF_X), si(P.ECEF_Y), si(P.ECEF_Z)])
    assert type(st) is AircraftState and st.t_s == pytest.approx(2.5, abs=1e-12)
    np.testing.assert_allclose(st.position_ned_m, ac.frame.ned_from_ecef(ecef), rtol=0, atol=1e-6)
    for got, props in (
        (st.velocity_ned_m_s, (P.V_NORTH, P.V_EAST, P.V_DOWN)),
        (st.velocity_body_m_s, (P.U_BODY, P.V_BODY, P.W_BODY)),
        (st.body_rates_rad_s, (P.P_RATE, P.Q_RATE, P.R_RATE)),
        ((st.roll_rad, st.pitch_rad, st.yaw_rad), (P.PHI, P.THETA, P.PSI)),
        ((st.airspeed_m_s, st.alpha_rad, st.beta_rad), (P.AIRSPEED, P.ALPHA, P.BETA)),
    ):
        assert [float(x).hex() for x in got] == [si(p).hex() for p in props]
    assert st.position_ned_m.flags.writeable and st.position_ned_m.shape == (3,)
    again = ac.state()  # nothing flown since: the same sample
    assert all(_same(st.__dict__[k], again.__dict__[k]) for k in st.__dict__)


def test_own_state_copies_every_field_of_own_state():
    rng = np.random.default_rng(2)
    st = AircraftState(
        0.5, *(rng.normal(size=3) for _ in range(3)), 0.1, 0.2, 0.3, rng.normal(size=3), 20.0, 0.05, 0.01
    )
    own = st.own_state()
    assert type(own) is OwnState and set(own.__dict__) == field_names(OwnState)
    assert own == OwnState(**{name: getattr(st, name) for name in field_names(OwnState)})


def test_log_columns_equal_numpy_array_of_the_rows():
    rng = np.random.default_rng(4)
    cases = [
        ([rng.normal(size=3) for _ in range(501)], (3,), float),
        ([tuple(rng.normal(size=2).tolist()) for _ in range(77)], (2,), float),
        ([(math.nan, math.nan) if k % 3 else np.array([1.0, -0.0]) for k in range(50)], (2,), float),
        ([np.array([k, k + 1]) for k in range(9)], (2,), float),  # integer arrays, cast as np.array does
        ([float(x) for x in rng.normal(size=40)], (), float),
        ([bool(x) for x in rng.integers(0, 2, 40)], (), bool),
        ([], (3,), float),
        ([], (), bool),
    ]
    for rows, shape, dtype in cases:
        want = np.array(rows, dtype=dtype).reshape(len(rows), *shape)
        assert _same(want, column(rows, shape, dtype))
    for ragged in ([(1.0, 2.0), (3.0,)], [np.ones(3), np.ones(2)]):
        with pytest.raises(ValueError):
            column(ragged, (2,), float)


def _intervals_reference(t, active):
    intervals, start = [], None
    for k in range(len(t)):
        if active[k] and start is None:
            start = t[k]
        elif not active[k] and start is not None:
            intervals.append((float(start), float(t[k])))
            start = None
    if start is not None:
        intervals.append((float(start), float(t[-1])))
    return intervals


def test_avoidance_intervals_and_switch_count_equal_the_element_loops():
    rng = np.random.default_rng(6)
    pairs = {("AVOID", "RETURN"), ("RETURN", "AVOID")}
    for n in (0, 1, 2, 50, 501):
        for _ in range(40):
            t = np.cumsum(rng.uniform(0.05, 0.15, n))
            active = rng.random(n) < rng.uniform(0.0, 1.0)
            assert avoidance_intervals(t, active) == _intervals_reference(t, active)
            modes = list(rng.choice(["MONITOR", "AVOID", "RETURN", "DONE"], n))
            want = sum(1 for a, b in itertools.pairwise(modes) if (a, b) in pairs)
            got = count_mode_switches(modes)
            assert type(got) is int and got == want


def _violated_reference(rel, horizontal_m, vertical_m):
    """cylinder_violated before step 14: the near intervals re-sampled, without the look at the samples first."""
    p = rel
    if p.shape[0] > 1:
        frac = np.linspace(0.0, 1.0, 21)[:-1]
        start, step = p[:-1], np.diff(p, axis=0)
        near = (np.hypot(start[:, 0], start[:, 1]) - np.hypot(step[:, 0], step[:, 1]) < horizontal_m + 1e-3) & (
            np.abs(start[:, 2]) - np.abs(step[:, 2]) < vertical_m + 1e-3
        )
        start, step = start[near], step[near]
        p = np.vstack([(start[:, None, :] + frac[None, :, None] * step[:, None, :]).reshape(-1, 3), rel[-1:]])
    return bool(np.any((np.hypot(p[:, 0], p[:, 1]) < horizontal_m) & (np.abs(p[:, 2]) < vertical_m)))


def test_cylinder_check_looking_at_the_samples_first_gives_the_same_answer():
    rng = np.random.default_rng(9)
    inside = 0
    for _ in range(1500):
        n = int(rng.integers(1, 80))
        rel = np.cumsum(rng.normal(0.0, rng.uniform(1.0, 60.0), (n, 3)), axis=0) + rng.normal(0.0, 150.0, 3)
        if rng.random() < 0.05:
            rel[rng.integers(n), rng.integers(3)] = _SPECIALS[rng.integers(3)]
        h_m, v_m = float(rng.uniform(20.0, 300.0)), float(rng.uniform(5.0, 80.0))
        with np.errstate(invalid="ignore"):  # the non-finite tracks
            got = cylinder_violated(rel, h_m, v_m)
            assert got == _violated_reference(rel, h_m, v_m)
        inside += got
    assert 200 < inside < 1300  # both answers occur


def test_true_bearing_is_the_bearing_of_the_target_rotated_into_body_axes():
    from saa_core.conventions import bearing_from_body, rotation_body_from_ned
    from study.encounter.engine import true_bearing

    rng = np.random.default_rng(13)
    for _ in range(3000):
        hs = AircraftState(
            0.0,
            rng.normal(0.0, 300.0, 3),
            np.zeros(3),
            np.zeros(3),
            float(rng.uniform(-1.5, 1.5)),
            float(rng.uniform(-0.7, 0.7)),
            float(rng.uniform(-4.0, 4.0)),
            np.zeros(3),
            20.0,
            0.0,
            0.0,
        )
        target = hs.position_ned_m + rng.normal(0.0, 800.0, 3)
        p_b = rotation_body_from_ned(hs.roll_rad, hs.pitch_rad, hs.yaw_rad) @ (target - hs.position_ned_m)
        assert true_bearing(hs, target) == pytest.approx(bearing_from_body(p_b), abs=1e-12)


class _Counting:
    """A vehicle whose k-th advance returns k, or raises at ``fail_at``; it logs the calls."""

    def __init__(self, fail_at: int | None = None) -> None:
        self.calls, self.fail_at = 0, fail_at

    def advance(self, dt_s: float) -> int:
        self.calls += 1
        if self.calls == self.fail_at:
            raise AircraftDiverged("intruder", self.calls * dt_s, "test")
        return self.calls


@pytest.mark.parametrize("n, chunk", [(0, 16), (1, 16), (500, 16), (33, 5), (7, 1)])
def test_flown_ahead_yields_every_advance_in_order(n, chunk):
    from study.encounter.engine import flown_ahead

    vehicle = _Counting()
    states = flown_ahead(vehicle, 0.1, n, chunk)
    got = []
    for _ in range(n):
        got.append(next(states))
        assert vehicle.calls <= min(n, len(got) + chunk)  # never more than a chunk ahead
    assert got == list(range(1, n + 1)) and vehicle.calls == n
    with pytest.raises(StopIteration):
        next(states)


@pytest.mark.parametrize("fail_at", [1, 2, 16, 17, 40])
def test_flown_ahead_raises_a_failure_where_its_state_would_be(fail_at):
    from study.encounter.engine import flown_ahead

    states = flown_ahead(_Counting(fail_at), 0.1, 60, 16)
    got = []
    with pytest.raises(AircraftDiverged, match="test") as info:
        for _ in range(60):
            got.append(next(states))
    assert got == list(range(1, fail_at)) and info.value.t_s == pytest.approx(0.1 * fail_at)


def test_an_intruder_flown_ahead_flies_and_fails_as_one_advanced_every_frame(monkeypatch):
    import dataclasses

    from study.encounter import engine
    from study.encounter.scenario import load_scenario
    from study.world.flight.vehicle import AircraftInit

    # the intruder's line descends at 10 deg from 40 m: it reaches the 20 m AGL limit about 6 s in
    sc = load_scenario("paper-1-head-on")
    intruder = AircraftInit(sc.intruder.aircraft, (300.0, 0.0, -40.0), math.pi, -0.1745, sc.intruder.airspeed_m_s)
    sc = dataclasses.replace(sc, intruder=intruder, duration_s=15.0)
    results = [engine.run_encounter(sc, saa_enabled=True)]
    monkeypatch.setattr(engine, "flown_ahead", lambda vehicle, dt_s, n, _: (vehicle.advance(dt_s) for _ in range(n)))
    results.append(engine.run_encounter(sc, saa_enabled=True))
    ahead, per_frame = results
    assert ahead.outcome is per_frame.outcome is engine.Outcome.DIVERGED
    assert ahead.failure.aircraft_name == "intruder" and ahead.error == per_frame.error
    assert 2.0 < ahead.failure.t_s < 12.0 and ahead.log.t_s.size < 120
    for f in dataclasses.fields(ahead.log):
        a, b = getattr(ahead.log, f.name), getattr(per_frame.log, f.name)
        if isinstance(a, np.ndarray):
            assert _same(a, b), f.name
        elif isinstance(a, dict):
            assert a.keys() == b.keys() and all(_same(a[k], b[k]) for k in a), f.name
        else:
            assert a == b, f.name
    assert repr(ahead.metrics) == repr(per_frame.metrics)
