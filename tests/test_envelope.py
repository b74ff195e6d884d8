"""Dynamic safety envelope: membership, exact nearest boundary point, evolution over updates."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st
from scipy.optimize import minimize_scalar

from saa_core.envelope import DynamicEnvelope, EnvelopeShape

N_SAMPLES = 20000


def _frame(q_dot: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Independent local axes: unit along q_dot (azimuth axis if zero) and its perpendicular."""
    heading = math.atan2(q_dot[1], q_dot[0])  # atan2(0, 0) = 0: the azimuth axis
    e1 = np.array([math.cos(heading), math.sin(heading)])
    return e1, np.array([-e1[1], e1[0]])


def _semi_major(centre_r, q_dot, alpha, active):
    return centre_r * (1.0 + alpha * math.hypot(*q_dot)) if active else centre_r


def _boundary_point(c, r, a, e1, e2, arc: str, param: float) -> np.ndarray:
    """Rear semicircle at angle param in [pi/2, 3pi/2], or forward half-ellipse at param in [-pi/2, pi/2]."""
    if arc == "rear":
        return c + r * math.cos(param) * e1 + r * math.sin(param) * e2
    return c + a * math.cos(param) * e1 + r * math.sin(param) * e2


def _dense_boundary(c, r, a, e1, e2) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    half = N_SAMPLES // 2
    rear = np.linspace(np.pi / 2, 3 * np.pi / 2, half)
    fwd = np.linspace(-np.pi / 2, np.pi / 2, half)
    pts_rear = c + np.outer(r * np.cos(rear), e1) + np.outer(r * np.sin(rear), e2)
    pts_fwd = c + np.outer(a * np.cos(fwd), e1) + np.outer(r * np.sin(fwd), e2)
    return np.vstack([pts_rear, pts_fwd]), rear, fwd


def _independent_contains(c, r, a, e1, point) -> bool:
    d = np.asarray(point) - c
    s = d @ e1
    t = d @ np.array([-e1[1], e1[0]])
    in_circle = s * s + t * t <= r * r
    in_forward_ellipse = s >= 0.0 and (s / a) ** 2 + (t / r) ** 2 <= 1.0
    return bool(in_circle or in_forward_ellipse)


def _boundary_residual(c, r, a, e1, e2, point) -> float:
    """Distance-like residual of the boundary equations: 0 on the boundary of L."""
    d = np.asarray(point) - c
    s, t = d @ e1, d @ e2
    tol = 1e-12
    rear = abs(math.hypot(s, t) - r) if s <= tol else math.inf
    # Residual of the ellipse equation scaled to an angular distance.
    fwd = abs(math.sqrt((s / a) ** 2 + (t / r) ** 2) - 1.0) * r if s >= -tol else math.inf
    return min(rear, fwd)


angles = st.floats(-0.6, 0.6)
shapes = st.builds(
    lambda cx, cy, r, qdx, qdy, alpha, active: (np.array([cx, cy]), r, np.array([qdx, qdy]), alpha, active),
    angles,
    angles,
    st.floats(0.01, 0.5),
    st.one_of(st.just(0.0), st.floats(-1.0, 1.0)),
    st.one_of(st.just(0.0), st.floats(-1.0, 1.0)),
    st.one_of(st.just(0.0), st.floats(0.0, 6.0)),
    st.booleans(),
)
points = st.one_of(st.just((0.0, 0.0)), st.tuples(st.floats(-1.5, 1.5), st.floats(-1.5, 1.5)))


def _check_nearest(params, point):
    c, r, q_dot, alpha, active = params
    shape = EnvelopeShape(c, r, q_dot, alpha, active)
    a = _semi_major(r, q_dot, alpha, active)
    e1, e2 = _frame(q_dot)
    p = np.asarray(point, dtype=float)
    where = shape.locate(p)
    q_n = where.nearest_rad
    dist = float(np.linalg.norm(q_n - p))
    assert abs(where.distance_rad - dist) < 1e-15

    # On the boundary, by the boundary equations and by the module's own distance.
    assert _boundary_residual(c, r, a, e1, e2, q_n) < 1e-9
    assert shape.locate(q_n).distance_rad < 1e-9

    # No boundary point is nearer: dense sampling, then a 1-D refinement around the best sample.
    pts, rear, fwd = _dense_boundary(c, r, a, e1, e2)
    dists = np.linalg.norm(pts - p, axis=1)
    k = int(np.argmin(dists))
    assert dists[k] >= dist - 1e-9
    arc, grid = ("rear", rear) if k < len(rear) else ("forward", fwd)
    j = k if arc == "rear" else k - len(rear)
    lo, hi = grid[max(j - 2, 0)], grid[min(j + 2, len(grid) - 1)]
    refined = minimize_scalar(
        lambda u: float(np.linalg.norm(_boundary_point(c, r, a, e1, e2, arc, u) - p)),
        bounds=(lo, hi),
        method="bounded",
        options={"xatol": 1e-13},
    ).fun
    assert dist <= refined + 1e-9

    # Membership agrees with the independent definition and with the sign of the distance (away from the boundary,
    # where one rounding in the rotation to local axes may flip a closed-set test).
    inside = _independent_contains(c, r, a, e1, p)
    sd = where.signed_distance_rad
    assert abs(abs(sd) - dist) < 1e-15
    assert where.inside == shape.contains(p)  # one membership test behind both queries
    if dist > 1e-12:
        assert shape.contains(p) == inside
        assert (sd < 0) == inside
    return inside


@settings(max_examples=250, deadline=None)
@given(params=shapes, point=points)
@example(params=(np.array([0.1, 0.0]), 0.2, np.array([-0.5, 0.0]), 2.0, True), point=(0.1, 0.0))  # at the centre
@example(params=(np.array([0.1, 0.0]), 0.2, np.array([0.0, 0.0]), 2.0, True), point=(0.0, 0.0))  # q_dot zero
@example(params=(np.array([0.1, 0.0]), 0.2, np.array([-0.5, 0.0]), 2.0, True), point=(0.0, 0.0))  # on major axis
@example(params=(np.array([0.0, 0.1]), 0.2, np.array([-0.5, 0.0]), 2.0, True), point=(0.0, 0.0))  # on minor axis
@example(params=(np.array([0.5, 0.0]), 0.2, np.array([-0.5, 0.0]), 2.0, True), point=(0.0, 0.0))  # ahead, outside
@example(params=(np.array([-0.3, 0.0]), 0.2, np.array([-0.5, 0.0]), 2.0, True), point=(0.0, 0.0))  # behind, outside
def test_nearest_boundary_point_is_on_boundary_and_nearest(params, point):
    _check_nearest(params, point)


def test_origin_inside_and_outside_both_exercised():
    rng = np.random.default_rng(2024)
    outcomes = []
    for _ in range(300):
        params = (
            rng.uniform(-0.6, 0.6, 2),
            rng.uniform(0.01, 0.5),
            rng.uniform(-1.0, 1.0, 2),
            rng.uniform(0.0, 6.0),
            bool(rng.integers(2)),
        )
        outcomes.append(_check_nearest(params, (0.0, 0.0)))
    assert 30 < sum(outcomes) < 270


def test_circle_closed_form():
    shape = EnvelopeShape([0.3, 0.4], 0.2)
    np.testing.assert_allclose(shape.locate().nearest_rad, [0.3 - 0.12, 0.4 - 0.16], atol=1e-15)
    assert shape.locate().signed_distance_rad == pytest.approx(0.5 - 0.2, abs=1e-15)
    inside = EnvelopeShape([0.03, 0.04], 0.2)
    np.testing.assert_allclose(inside.locate().nearest_rad, [0.03 - 0.12, 0.04 - 0.16], atol=1e-15)
    assert inside.locate().signed_distance_rad == pytest.approx(-(0.2 - 0.05), abs=1e-15)


def test_head_on_moving_away_tip_and_junction():
    # Intruder dead ahead, drifting right at 0.5 rad/s with alpha 2 s: a = 2 r along +azimuth.
    shape = EnvelopeShape([0.0, 0.0], 0.1, [0.5, 0.0], 2.0, True)
    assert shape.semi_major_rad == pytest.approx(0.2)
    assert shape.contains((0.199, 0.0)) and not shape.contains((-0.101, 0.0))
    # From the centre every junction/rear point is at distance r; the answer must be at distance r.
    assert np.linalg.norm(shape.locate().nearest_rad) == pytest.approx(0.1, abs=1e-15)
    # A point ahead on the major axis beyond (a^2 - b^2)/a = 0.15: nearest point is the tip.
    np.testing.assert_allclose(shape.locate((0.18, 0.0)).nearest_rad, [0.2, 0.0], atol=1e-15)
    # Closer to the centre on the major axis the nearest point leaves the axis: x0 = a^2 y0 / (a^2 - b^2).
    q_n = shape.locate((0.06, 0.0)).nearest_rad
    assert q_n[0] == pytest.approx(0.04 * 0.06 / 0.03, abs=1e-12)
    assert (q_n[0] / 0.2) ** 2 + (q_n[1] / 0.1) ** 2 == pytest.approx(1.0, abs=1e-12)


def test_inactive_or_still_ellipse_is_the_circle():
    circle = EnvelopeShape([0.1, -0.2], 0.15)
    for shape in (
        EnvelopeShape([0.1, -0.2], 0.15, [0.4, 0.3], 3.0, False),
        EnvelopeShape([0.1, -0.2], 0.15, [0.0, 0.0], 3.0, True),
        EnvelopeShape([0.1, -0.2], 0.15, [0.4, 0.3], 0.0, True),
    ):
        assert not shape.has_ellipse
        np.testing.assert_allclose(shape.locate().nearest_rad, circle.locate().nearest_rad, atol=1e-15)


def test_boundary_polyline_lies_on_boundary_and_closes():
    c, r, q_dot, alpha = np.array([0.2, -0.1]), 0.12, np.array([-0.3, 0.4]), 1.5
    shape = EnvelopeShape(c, r, q_dot, alpha, True)
    line = shape.boundary_polyline(401)
    assert line.shape == (401, 2)
    np.testing.assert_allclose(line[0], line[-1], atol=1e-15)
    e1, e2 = _frame(q_dot)
    a = _semi_major(r, q_dot, alpha, True)
    assert max(_boundary_residual(c, r, a, e1, e2, p) for p in line) < 1e-12
    # The polyline reaches the tip of S: a = r (1 + 1.5 * 0.5).
    assert np.max((line - c) @ e1) == pytest.approx(r * 1.75, rel=1e-4)


def test_dynamic_envelope_evolution():
    env = DynamicEnvelope(r0_rad=0.1, eps0_rad=0.01, eps1_rad_s=0.2, alpha_s=2.0)
    assert not env.active and env.shape is None and env.updates == 0
    radii = [env.update([0.05 * i, 0.0], [0.0, 0.0]).radius_rad for i in range(5)]
    np.testing.assert_allclose(radii, [0.10, 0.11, 0.12, 0.13, 0.14], atol=1e-15)
    assert env.updates == 5 and env.active
    np.testing.assert_allclose(env.shape.centre_rad, [0.2, 0.0])
    # Threshold on |q_dot| is strict: 0.2 rad/s exactly keeps L = O.
    assert not env.update([0.0, 0.0], [0.12, 0.16]).has_ellipse
    slow_then_fast = env.update([0.0, 0.0], [0.12, 0.17])
    assert slow_then_fast.ellipse_active
    assert slow_then_fast.semi_major_rad == pytest.approx(0.16 * (1 + 2.0 * math.hypot(0.12, 0.17)))
    env.eliminate()
    assert not env.active and env.shape is None and env.updates == 0
    assert env.update([0.0, 0.0], [0.0, 0.0]).radius_rad == 0.1
    # Without growth (a variant's frame without a detection) the radius holds; the first update is r0 regardless.
    assert env.update([0.0, 0.0], [0.0, 0.0], grow=False).radius_rad == 0.1
    assert env.update([0.0, 0.0], [0.0, 0.0]).radius_rad == pytest.approx(0.11, abs=1e-15)
    env.eliminate()
    assert env.update([0.0, 0.0], [0.0, 0.0], grow=False).radius_rad == 0.1


@pytest.mark.parametrize(
    ("call", "field"),
    [
        (lambda: DynamicEnvelope(0.0, 0.01, 0.2, 1.0), "r0_rad"),
        (lambda: DynamicEnvelope(0.1, -0.01, 0.2, 1.0), "eps0_rad"),
        (lambda: DynamicEnvelope(0.1, 0.01, math.nan, 1.0), "eps1_rad_s"),
        (lambda: DynamicEnvelope(0.1, 0.01, 0.2, -1.0), "alpha_s"),
        (
            lambda: DynamicEnvelope(0.1, 0.01, 0.2, 1.0).update([0.0, math.nan], [0.0, 0.0]),
            "^centre_rad must be finite",
        ),
        (
            lambda: DynamicEnvelope(0.1, 0.01, 0.2, 1.0).update([0.0, 0.0], [0.0, 0.0, 0.0]),
            "^q_dot_rad_s must be a pair",
        ),
        (lambda: EnvelopeShape([0.0, 0.0], math.inf), "radius_rad"),
        (lambda: EnvelopeShape([0.0], 0.1), "centre_rad"),
        (lambda: EnvelopeShape([0.0, 0.0], 0.1).contains([math.nan, 0.0]), "point"),
        (lambda: EnvelopeShape([0.0, 0.0], 0.1).locate((0.0, math.inf)), "point"),
        (lambda: EnvelopeShape([0.0, 0.0], 0.1).boundary_polyline(2), "n"),
    ],
)
def test_bad_input_names_the_field(call, field):
    with pytest.raises(ValueError, match=field):
        call()


def test_membership_matches_independent_definition_on_random_points():
    rng = np.random.default_rng(99)
    for _ in range(20):
        c, r = rng.uniform(-0.5, 0.5, 2), rng.uniform(0.02, 0.4)
        q_dot, alpha = rng.uniform(-1.0, 1.0, 2), rng.uniform(0.0, 5.0)
        shape = EnvelopeShape(c, r, q_dot, alpha, True)
        a = _semi_major(r, q_dot, alpha, True)
        e1, _ = _frame(q_dot)
        pts = c + rng.uniform(-1.0, 1.0, (500, 2)) * a
        got = [shape.contains(p) for p in pts]
        expected = [_independent_contains(c, r, a, e1, p) for p in pts]
        assert got == expected
        assert 0 < sum(got) < len(got)
