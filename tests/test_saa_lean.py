"""The supervisor's per-frame path on floats (docs/speed.md) against the checked, array-based code it replaces.

Every comparison is bit for bit (``_same``: equal bytes of every float and array), over random inputs drawn from a
seeded generator.
"""

import math
import struct

import numpy as np
import pytest

from saa_core.camera import PinholeCamera
from saa_core.controllers import avoidance_rates, return_bearing, returning_rates, saturate, saturated
from saa_core.envelope import DynamicEnvelope, EnvelopeShape
from saa_core.estimator import BearingEstimator
from saa_core.params import SAAParams
from saa_core.readings import EnvelopeReading
from saa_core.supervisor import Command, IntruderTrack, Mode, Supervisor
from saa_core.types import Bearing, OwnState, field_names

P = SAAParams()
CAMERA = PinholeCamera()


def _key(value):
    if isinstance(value, np.ndarray):
        return value.dtype.str, value.shape, value.tobytes()
    if isinstance(value, float):
        return struct.pack("<d", value)
    return repr(value)


def _same(a: Command, b: Command) -> bool:
    names = sorted(field_names(Command))
    return [_key(getattr(a, n)) for n in names] == [_key(getattr(b, n)) for n in names]


def test_saturated_equals_saturate_bit_for_bit():
    rng = np.random.default_rng(3)
    values = [
        *rng.normal(0.0, 0.6, 3000).tolist(),
        0.0,
        -0.0,
        math.nan,
        math.inf,
        -math.inf,
        P.pitch_rate_limit_rad_s,
        -P.yaw_rate_limit_rad_s,
    ]
    for q, r in zip(values, rng.permutation(values).tolist(), strict=True):
        ref = saturate(q, r, P)
        got = saturated(q, r, P.pitch_rate_limit_rad_s, P.yaw_rate_limit_rad_s)
        assert [_key(x) for x in got[:2]] == [_key(ref.pitch_rate_rad_s), _key(ref.yaw_rate_rad_s)]
        assert got[2] == ref.saturated


def _random_shapes(rng, n):
    for _ in range(n):
        q = rng.normal(0.0, 0.3, 2)
        q_dot = rng.normal(0.0, 0.05, 2) * rng.choice([0.0, 1e-310, 1.0, 10.0])
        yield q, float(rng.uniform(0.02, 0.4)), q_dot, float(rng.choice([0.0, 1.0, 5.0])), bool(rng.random() < 0.7)


def test_nearest_and_contains_equals_the_two_queries():
    rng = np.random.default_rng(5)
    for q, r, q_dot, alpha, active in _random_shapes(rng, 1500):
        shape = EnvelopeShape(q, r, q_dot, alpha, active)
        # the forward direction, points near the boundary and the centre itself
        for x, y in [(0.0, 0.0), tuple(q.tolist()), *rng.normal(q, 1.2 * r, (4, 2)).tolist()]:
            n0, n1, inside = shape.nearest_and_contains_xy(x, y)
            assert (_key(n0), _key(n1)) == tuple(map(_key, shape.nearest_boundary_xy(x, y)))
            assert inside == shape.contains_xy(x, y)


def test_lazy_arrays_of_a_checked_shape_equal_the_constructors():
    rng = np.random.default_rng(7)
    for q, r, q_dot, alpha, active in _random_shapes(rng, 300):
        q0, q1 = q.tolist()
        d0, d1 = q_dot.tolist()
        lean = EnvelopeShape._checked(q0, q1, r, d0, d1, alpha, active, math.hypot(d0, d1))
        ref = EnvelopeShape(q, r, q_dot, alpha, active)
        assert "centre_rad" not in lean.__dict__  # not built until read
        for name in ("centre_rad", "q_dot_rad_s"):
            got = getattr(lean, name)
            assert _key(got) == _key(getattr(ref, name)) and not got.flags.writeable
            assert getattr(lean, name) is got  # built once
        for name in ("radius_rad", "alpha_s", "ellipse_active", "semi_major_rad", "has_ellipse"):
            assert _key(getattr(lean, name)) == _key(getattr(ref, name))
        assert np.array_equal(lean.axes, ref.axes)
    with pytest.raises(AttributeError, match="no attribute 'centre'"):
        _ = lean.centre


def _own(t, rng, yaw_rate=0.0):
    return OwnState(
        t,
        np.array([20.0 * t, rng.normal(0.0, 5.0), -100.0]),
        np.array([20.0, *rng.normal(0.0, 0.5, 2)]),
        float(rng.normal(0.0, 0.05)),
        float(rng.normal(0.0, 0.05)),
        float(rng.normal(0.0, 0.3)),
        np.array([0.0, float(rng.normal(0.0, 0.02)), yaw_rate]),
    )


def _bearings(rng, n):
    """A slowly drifting bearing with misses, NaNs, an out-of-view and gated outliers, and late captures."""
    az, el = rng.normal(0.0, 0.02, 2).tolist()
    drift = float(rng.uniform(0.002, 0.014))  # fast drifts leave the envelope (RETURN), then the view (DONE)
    for k in range(n):
        t = 0.1 * k
        az, el = az + float(rng.normal(drift, 0.002)), el + float(rng.normal(0.0, 0.001))
        u = rng.random()
        if u < 0.15:
            yield t, None
        elif u < 0.18:
            yield t, Bearing(t, math.nan, el)
        elif u < 0.21:
            yield t, Bearing(t, az + 0.4, el - 0.3)  # far off the track: gated
        elif u < 0.23:
            yield t, Bearing(t, 2.5, 0.0)  # behind the camera: dropped
        elif u < 0.3 and k > 2:
            yield t, Bearing(t - 0.2, az, el)  # delivered two frames late
        else:
            yield t, Bearing(t, az + float(rng.normal(0.0, 0.001)), el)


def test_estimator_floats_mirror_its_filter_state():
    """``advance`` reads the state as ``_xs``; it must be the filter's ``x`` after every frame (then the gate and
    the estimate see what ``float(x[i])`` gave), and ``step`` must hand out ``advance``'s numbers."""
    rng = np.random.default_rng(11)
    for _ in range(20):
        lean, ref = BearingEstimator(P, in_view=CAMERA.in_view), BearingEstimator(P, in_view=CAMERA.in_view)
        for t, bearing in _bearings(rng, 60):
            own = _own(t, rng)
            out = lean.advance(t, bearing, own, P.d_min_m)
            est = ref.step(t, bearing, own)
            assert (out is None) == (est is None)
            if out is None:
                continue
            assert lean._xs == lean._x.tolist() and lean._x.tobytes() == ref._x.tobytes()
            assert [_key(v) for v in out[:6]] == [
                _key(v) for v in (*est.q.tolist(), *est.q_dot.tolist(), *est.de_dt.tolist())
            ]
            assert out[6] == est.updated


def _reference_step(
    sup: Supervisor, track: IntruderTrack, env: DynamicEnvelope, state: dict, t, bearing, own, waypoint, range_m
):
    """The supervisor's frame from the checked array functions (the form before the float path)."""
    est, lost = track.update(t, bearing, own, range_m)
    if est is None:
        state["mode"] = Mode.IDLE
        return track.command(t, Mode.IDLE)
    if lost:
        cmd = track.command(t, Mode.DONE, q=est.q, q_dot=est.q_dot, consecutive_misses=est.consecutive_misses)
        track.drop()
        env.eliminate()
        state["mode"] = Mode.DONE
        return cmd
    shape = env.update(est.q, est.q_dot)
    q_n = shape.nearest_boundary_point()
    inside = shape.contains((0.0, 0.0))
    depth, tol = math.hypot(*q_n.tolist()), P.return_tolerance_rad
    mode = Mode.MONITOR if state["mode"] in (Mode.IDLE, Mode.DONE) else state["mode"]
    if mode is Mode.MONITOR and inside and shape.radius_rad > P.r_th_rad + 1e-9:
        mode = Mode.AVOID
    elif mode is Mode.AVOID and (not inside or depth <= tol):
        mode = Mode.RETURN
    elif mode is Mode.RETURN and inside and depth > tol:
        mode = Mode.AVOID
    state["mode"] = mode
    (h0, h1), (n0, n1), (q0, q1) = est.de_dt.tolist(), q_n.tolist(), est.q.tolist()
    if P.compensate_envelope_growth:
        h0 += (n0 - q0) * P.eps0_rad * P.saa_rate_hz / shape.radius_rad
        h1 += (n1 - q1) * P.eps0_rad * P.saa_rate_hz / shape.radius_rad
    telemetry = dict(
        radius_rad=shape.radius_rad,
        a_rad=shape.semi_major_rad,
        b_rad=shape.semi_minor_rad,
        ellipse_active=shape.ellipse_active,
        q=est.q,
        q_dot=est.q_dot,
        q_n=q_n,
        e=q_n,
        de_dt_hat=np.array((h0, h1)),
        forward_in_envelope=inside,
    )
    if mode is Mode.MONITOR:
        return track.command(t, mode, **telemetry)
    if mode is Mode.AVOID:
        rates = avoidance_rates(q_n, telemetry["de_dt_hat"], own.velocity_body_m_s, P, range_m)
    else:
        q_d, d_c = return_bearing(waypoint, own.position_ned_m, own.roll_rad, own.pitch_rad, own.yaw_rad)
        rates = returning_rates(q_d, d_c, own.velocity_body_m_s, P)
        telemetry["q_d"] = q_d
    return track.flying(t, mode, rates, **telemetry)


@pytest.mark.parametrize("oracle", [False, True])
def test_supervisor_equals_the_checked_array_path(oracle):
    rng = np.random.default_rng(13 + oracle)
    modes = set()
    for _ in range(12):
        sup = Supervisor(P, CAMERA)
        track, env = IntruderTrack(P, CAMERA), DynamicEnvelope(P.r0_rad, P.eps0_rad, P.eps1_rad_s, P.alpha_s)
        state = {"mode": Mode.IDLE}
        yaw_rate = 0.0
        for t, bearing in _bearings(rng, 90):
            own = _own(t, rng, yaw_rate)
            waypoint = np.array([20.0 * t + 300.0, float(rng.normal(0.0, 50.0)), -100.0])
            range_m = float(rng.uniform(50.0, 900.0)) if oracle else None
            cmd = sup.step(t, bearing, own, waypoint, range_m)
            ref = _reference_step(sup, track, env, state, t, bearing, own, waypoint, range_m)
            assert _same(cmd, ref), (t, cmd, ref)
            assert cmd.__dict__.keys() == field_names(Command)
            modes.add(cmd.mode)
            yaw_rate = cmd.yaw_rate_rad_s  # the host turns as commanded, so the rates feed back
    assert {Mode.IDLE, Mode.MONITOR, Mode.AVOID, Mode.RETURN, Mode.DONE} <= modes  # every branch was compared


def test_folded_checks_still_raise_for_the_same_inputs():
    rng = np.random.default_rng(17)
    waypoint = np.array([500.0, 0.0, -100.0])
    for start_track in (False, True):
        for bad in ("velocity", "rates"):
            sup = EnvelopeReading(P, CAMERA)
            if start_track:
                sup.step(0.0, Bearing(0.0, 0.01, 0.0), _own(0.0, rng), waypoint)
            own = _own(0.1, rng)
            field = {"velocity": "velocity_body_m_s", "rates": "body_rates_rad_s"}[bad]
            vector = getattr(own, field).copy()
            vector[1] = math.nan
            broken = OwnState(**{**own.__dict__, field: vector})
            with pytest.raises(ValueError, match="body_rates_rad_s and own.velocity_body_m_s must be finite"):
                sup.step(0.1, None, broken, waypoint)
        with pytest.raises(ValueError, match="range_m"):
            EnvelopeReading(P, CAMERA).step(0.0, None, _own(0.0, rng), waypoint, range_m=True)
        with pytest.raises(ValueError, match="t_s must not go backwards"):
            sup = Supervisor(P, CAMERA)
            sup.step(1.0, Bearing(1.0, 0.01, 0.0), _own(1.0, rng), waypoint)
            sup.step(0.9, None, _own(0.9, rng), waypoint)


def test_with_fields_equals_dataclasses_replace_and_leaves_both_inputs_alone():
    import dataclasses

    from saa_core.readings import _HOLD_FIELDS
    from saa_core.types import with_fields

    sup = EnvelopeReading(P, CAMERA)
    cmd = sup.step(0.0, Bearing(0.0, 0.01, 0.0), _own(0.0, np.random.default_rng(19)), np.array([500.0, 0.0, -1e2]))
    before, changes = repr(cmd), dict(_HOLD_FIELDS)
    held = with_fields(cmd, _HOLD_FIELDS)
    assert repr(held) == repr(dataclasses.replace(cmd, **_HOLD_FIELDS))
    assert held.mode is Mode.RETURN and held.active and held.returning_after_loss and held.yaw_rate_rad_s == 0.0
    assert repr(cmd) == before and _HOLD_FIELDS == changes  # neither input changed
    with pytest.raises(dataclasses.FrozenInstanceError):
        held.active = False


def test_filterpy_update_gives_the_same_numbers_for_a_column_measurement():
    """The estimator hands ``filterpy.kalman.update`` its measurement as a (2, 1) column instead of a (2,) vector."""
    from filterpy.kalman import update

    from saa_core.estimator import _H

    rng = np.random.default_rng(23)
    r = np.eye(2) * P.bearing_sigma_rad**2
    for _ in range(500):
        a = rng.normal(0.0, 1e-2, (4, 4))
        p = a @ a.T + np.diag(rng.uniform(1e-8, 1e-4, 4))  # a covariance: symmetric positive definite
        x = rng.normal(0.0, 0.3, 4)
        z0, z1 = (x[:2] + rng.normal(0.0, 0.01, 2)).tolist()
        x_col, p_col = update(x, p, np.array([[z0], [z1]]), r, _H)
        x_vec, p_vec = update(x, p, np.array([z0, z1]), r, _H)
        assert x_col.shape == (4,) and x_col.tobytes() == x_vec.tobytes() and p_col.tobytes() == p_vec.tobytes()
