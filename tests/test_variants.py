"""The envelope variants (saa_core.variants): each change does what docs/method-variants.md says, nothing more."""

import dataclasses
import math

import numpy as np
import pytest

from saa_core.camera import PinholeCamera
from saa_core.envelope import EnvelopeShape
from saa_core.params import SAAParams
from saa_core.supervisor import Mode, Supervisor
from saa_core.types import Bearing
from saa_core.variants import EnvelopeVariant, horizontal_exit
from study.encounter.engine import run_encounter
from study.encounter.reference import head_on_reference, reference_scenario
from tests.test_logic_template import DT, WAYPOINT, own

P = SAAParams()
CAMERA = PinholeCamera()


def test_with_every_change_off_it_flies_as_the_supervisor():
    # The variant's hooks at their defaults must be the paper's rules: every field of every frame equal.
    rng = np.random.default_rng(4)
    a, b = EnvelopeVariant(P, CAMERA), Supervisor(P, CAMERA)
    modes = set()
    for k in range(120):
        t = k * DT
        az = 0.02 + 0.004 * k + rng.normal(0.0, 0.002)
        bearing = Bearing(t, az, 0.03) if k < 100 else None
        o = own(t, yaw_rate=0.1 if k > 40 else 0.0, yaw=0.01 * k)
        ca, cb = a.step(t, bearing, o, WAYPOINT), b.step(t, bearing, o, WAYPOINT)
        for f in dataclasses.fields(ca):
            x, y = getattr(ca, f.name), getattr(cb, f.name)
            assert x is y if isinstance(x, Mode) else np.array_equal(x, y, equal_nan=True), (k, f.name)
        modes.add(ca.mode)
    assert {Mode.IDLE, Mode.MONITOR, Mode.AVOID, Mode.DONE} <= modes


def test_memory_keeps_the_track_past_the_view_edge_until_abeam_and_continues_it_on_redetection():
    logic = EnvelopeVariant(P, CAMERA, memory=True)
    # 30 frames in view drifting at 0.3 rad/s (line-of-sight rate), then nothing: the prediction carries on.
    cmds = []
    for k in range(200):
        t = k * DT
        b = Bearing(t, 0.5 + 0.03 * k, 0.0) if k < 30 else None
        cmds.append(logic.step(t, b, own(t), WAYPOINT))
    modes = [c.mode for c in cmds]
    k_done = modes.index(Mode.DONE)
    # Out of the real view (55 deg = 0.96 rad) at k ~ 16 of the drift... but lost only once past 90 deg.
    assert abs(cmds[k_done - 1].q[0]) < math.pi / 2 <= abs(cmds[k_done].q[0]) + 0.03 + 1e-9
    assert all(not CAMERA.in_view(c.q[0], 0.0) for c in cmds[32:k_done])  # remembered outside the view
    # The radius froze once detections stopped (growth is evidence of persistence in view).
    assert cmds[k_done - 1].radius_rad == pytest.approx(P.r0_rad + 15 * P.eps0_rad)  # in view up to k = 15

    logic = EnvelopeVariant(P, CAMERA, memory=True)
    radii = []
    for k in range(60):
        t = k * DT
        b = Bearing(t, 0.1, 0.0) if (k < 20 or k >= 30) else None  # a 1 s gap
        radii.append(logic.step(t, b, own(t), WAYPOINT).radius_rad)
    assert radii[30] == pytest.approx(radii[19] + P.eps0_rad)  # continued, not restarted at r0


def test_horizontal_exit_is_on_the_boundary_and_the_nearer_side():
    # Circle: the exits are q0 +- sqrt(r^2 - q1^2) = 0.577, -0.377; the nearer is on the left.
    circle = EnvelopeShape(np.array([0.1, 0.15]), 0.5)
    assert horizontal_exit(circle) == pytest.approx(0.1 - math.sqrt(0.25 - 0.0225), abs=1e-9)
    # With the half-ellipse stretched to the right, the exit found is still on L's boundary.
    shape = EnvelopeShape(np.array([0.1, 0.15]), 0.5, np.array([0.3, 0.1]), 1.0, True)
    x = horizontal_exit(shape)
    inward = math.copysign(1e-7, x)
    assert shape.contains((x - inward, 0.0)) and not shape.contains((x + inward, 0.0))


def test_horizontal_commands_level_the_nose_and_turn_only():
    logic = EnvelopeVariant(P, CAMERA, horizontal=True, level_gain_1_s=0.5)
    for k in range(40):
        t = k * DT
        cmd = logic.step(t, Bearing(t, 0.02, 0.05), own(t, pitch=0.1), WAYPOINT)
    assert cmd.mode is Mode.AVOID
    assert cmd.q_n[1] == 0.0
    assert cmd.pitch_rate_rad_s == pytest.approx(-0.05)
    assert cmd.yaw_rate_rad_s != 0.0


def _head_on(logic):
    host, intruder = head_on_reference(1500.0)
    sc = reference_scenario(host, intruder, P, duration_s=60.0)
    return run_encounter(dataclasses.replace(sc, logic=logic)).metrics


def test_hysteresis_switches_far_less_than_the_paper_band():
    paper, hyst = _head_on("envelope"), _head_on("envelope_hysteresis")
    assert paper["n_switches"] > 40
    assert hyst["n_switches"] < 0.7 * paper["n_switches"]  # measured 50 against 92


def test_a_bad_option_is_rejected_by_name():
    with pytest.raises(ValueError, match="margin_rad"):
        EnvelopeVariant(P, CAMERA, margin_rad=-0.1)
    with pytest.raises(ValueError, match="passed_azimuth_rad"):
        EnvelopeVariant(P, CAMERA, memory=True, passed_azimuth_rad=0.2)
