"""Pinhole camera: closed-form pixel geometry, round trips, field-of-view membership."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from saa_core.camera import PinholeCamera
from saa_core.conventions import bearing_from_body, line_of_sight_body

CAM = PinholeCamera()


def test_default_intrinsics_closed_form():
    # W/2 = fx tan(55 deg), H/2 = fy tan(35 deg).
    assert CAM.fx_px == pytest.approx(960.0 / math.tan(math.radians(55.0)), rel=1e-12)
    assert CAM.fy_px == pytest.approx(540.0 / math.tan(math.radians(35.0)), rel=1e-12)
    assert CAM.fx_px == pytest.approx(672.199, abs=1e-3)
    assert CAM.fy_px == pytest.approx(771.200, abs=1e-3)
    assert (CAM.cx_px, CAM.cy_px) == (960.0, 540.0)
    np.testing.assert_allclose(
        CAM.camera_matrix(), [[CAM.fx_px, 0.0, 960.0], [0.0, CAM.fy_px, 540.0], [0.0, 0.0, 1.0]], rtol=0, atol=0
    )


def test_image_edges_are_the_half_fovs():
    # Centre row: the left and right edges are at -+55 deg; centre column: top and bottom at +-35 deg.
    assert CAM.pixel_to_bearing(0.0, 540.0) == pytest.approx((-math.radians(55.0), 0.0), abs=1e-12)
    assert CAM.pixel_to_bearing(1920.0, 540.0) == pytest.approx((math.radians(55.0), 0.0), abs=1e-12)
    assert CAM.pixel_to_bearing(960.0, 0.0) == pytest.approx((0.0, math.radians(35.0)), abs=1e-12)
    assert CAM.pixel_to_bearing(960.0, 1080.0) == pytest.approx((0.0, -math.radians(35.0)), abs=1e-12)
    assert CAM.bearing_to_pixel(0.0, 0.0) == pytest.approx((960.0, 540.0), abs=1e-12)


def test_signs_right_is_plus_u_up_is_minus_v():
    u, v = CAM.bearing_to_pixel(0.2, 0.1)
    assert u > CAM.cx_px and v < CAM.cy_px


def test_camera_matrix_projects_like_bearing_to_pixel():
    rng = np.random.default_rng(11)
    for az, el in rng.uniform([-0.9, -0.6], [0.9, 0.6], size=(100, 2)):
        p_b = 300.0 * line_of_sight_body(az, el)
        uvw = CAM.camera_matrix() @ np.array([p_b[1], p_b[2], p_b[0]])
        np.testing.assert_allclose(uvw[:2] / uvw[2], CAM.bearing_to_pixel(az, el), rtol=0, atol=1e-9)


@settings(max_examples=300, deadline=None)
@given(u=st.floats(-500.0, 2500.0), v=st.floats(-500.0, 1500.0))
def test_pixel_bearing_pixel_round_trip(u, v):
    az, el = CAM.pixel_to_bearing(u, v)
    assert CAM.bearing_to_pixel(az, el) == pytest.approx((u, v), abs=1e-8)
    # Independent check: the ray through the pixel, rebuilt from the conventions page, has these bearings.
    ray_b = np.array([1.0, (u - CAM.cx_px) / CAM.fx_px, (v - CAM.cy_px) / CAM.fy_px])
    assert bearing_from_body(ray_b) == pytest.approx((az, el), abs=1e-12)


@settings(max_examples=300, deadline=None)
@given(az=st.floats(-1.5, 1.5), el=st.floats(-1.5, 1.5))
def test_bearing_pixel_bearing_round_trip(az, el):
    u, v = CAM.bearing_to_pixel(az, el)
    assert CAM.pixel_to_bearing(u, v) == pytest.approx((az, el), abs=1e-9)


def test_arrays_in_arrays_out():
    az = np.array([0.0, 0.3, -0.4])
    el = np.array([0.0, -0.2, 0.5])
    u, v = CAM.bearing_to_pixel(az, el)
    assert u.shape == v.shape == (3,)
    az2, el2 = CAM.pixel_to_bearing(u, v)
    np.testing.assert_allclose(az2, az, atol=1e-12)
    np.testing.assert_allclose(el2, el, atol=1e-12)
    np.testing.assert_array_equal(CAM.in_view(az, el), [True, True, True])
    assert isinstance(CAM.in_view(0.0, 0.0), bool)


def test_in_view_agrees_with_dense_projection_of_body_points():
    rng = np.random.default_rng(5)
    az = rng.uniform(-np.pi, np.pi, 20000)
    el = rng.uniform(-np.pi / 2, np.pi / 2, 20000)
    got = CAM.in_view(az, el)
    # Independent: project body points with u = cx + fx y/x, v = cy + fy z/x from the conventions page.
    p_b = np.stack([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), -np.sin(el)])
    with np.errstate(divide="ignore", invalid="ignore"):
        u = CAM.cx_px + CAM.fx_px * p_b[1] / p_b[0]
        v = CAM.cy_px + CAM.fy_px * p_b[2] / p_b[0]
    expected = (p_b[0] > 0) & (u >= 0) & (u <= 1920) & (v >= 0) & (v <= 1080)
    np.testing.assert_array_equal(got, expected)
    assert 0.05 < expected.mean() < 0.5  # both outcomes well represented


def test_in_view_edges_and_behind():
    half_h = math.radians(55.0)
    assert CAM.in_view(half_h - 1e-9, 0.0) and not CAM.in_view(half_h + 1e-9, 0.0)
    # Behind the camera: the mirror image of a central bearing projects to the centre but is not in view.
    assert not CAM.in_view(math.pi, 0.0)
    assert not CAM.in_view(0.0, math.pi / 2)
    # Corner bearings: at full half-azimuth the vertical extent shrinks, since v = cy - fy tan(el) / cos(az).
    el_corner = math.atan(math.tan(math.radians(35.0)) * math.cos(half_h))
    assert CAM.in_view(half_h - 1e-6, el_corner - 1e-6)
    assert not CAM.in_view(half_h - 1e-6, el_corner + 1e-6)


def test_contains_pixel():
    assert CAM.contains_pixel(0.0, 0.0) and CAM.contains_pixel(1920.0, 1080.0)
    assert not CAM.contains_pixel(-0.1, 5.0) and not CAM.contains_pixel(5.0, 1080.1)
    np.testing.assert_array_equal(CAM.contains_pixel([10.0, 2000.0], [10.0, 10.0]), [True, False])


@settings(max_examples=200, deadline=None)
@given(st.floats(-0.9, 0.9), st.floats(-0.6, 0.6), st.floats(1.0, 5000.0))
def test_pixel_of_body_point_is_the_pixel_of_its_bearing(az, el, range_m):
    # The y/x pinhole of a body point against the tan form of its bearing (independent arithmetic).
    x, y, z = range_m * line_of_sight_body(az, el)
    np.testing.assert_allclose(CAM.pixel_of_body_xyz(x, y, z), CAM.bearing_to_pixel(az, el), rtol=0, atol=1e-7)


def test_pixel_of_body_point_closed_form_and_behind():
    # 100 m ahead, 10 m right, 5 m down: u = 960 + fx / 10, v = 540 + fy / 20.
    u, v = CAM.pixel_of_body_xyz(100.0, 10.0, 5.0)
    assert u == pytest.approx(960.0 + CAM.fx_px / 10.0, abs=1e-12)
    assert v == pytest.approx(540.0 + CAM.fy_px / 20.0, abs=1e-12)
    assert CAM.pixel_of_body_xyz(0.0, 1.0, 0.0) is None and CAM.pixel_of_body_xyz(-5.0, 0.0, 0.0) is None


def test_contains_pixel_floats_match_arrays():
    for u, v in ((0.0, 0.0), (1920.0, 1080.0), (-1e-9, 3.0), (3.0, 1080.0 + 1e-9), (960.0, 540.0)):
        assert CAM.contains_pixel(u, v) == bool(CAM.contains_pixel(np.array([u]), np.array([v]))[0])
    with pytest.raises(ValueError, match="v_px"):
        CAM.contains_pixel(1.0, math.nan)


def test_behind_bearing_cannot_be_projected():
    with pytest.raises(ValueError, match="azimuth_rad"):
        CAM.bearing_to_pixel(math.pi, 0.0)


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"width_px": 0}, "width_px"),
        ({"height_px": -5}, "height_px"),
        ({"hfov_rad": math.pi}, "hfov_rad"),
        ({"vfov_rad": float("nan")}, "vfov_rad"),
        ({"hfov_rad": 0.0}, "hfov_rad"),
    ],
)
def test_bad_parameters_name_the_field(kwargs, field):
    with pytest.raises(ValueError, match=field):
        PinholeCamera(**kwargs)


def test_nan_inputs_raise():
    with pytest.raises(ValueError, match="u_px"):
        CAM.pixel_to_bearing(float("nan"), 0.0)
    with pytest.raises(ValueError, match="elevation_rad"):
        CAM.in_view(0.0, np.array([0.0, np.nan]))
