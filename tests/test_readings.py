"""The post-end readings of the envelope method (saa_core.readings) against the template and their definitions."""

import math

import numpy as np
import pytest

from saa_core.camera import PinholeCamera
from saa_core.controllers import return_bearing, returning_omega, saturate
from saa_core.logic import make_logic
from saa_core.params import AFTER_END, SAAParams
from saa_core.readings import EnvelopeReading
from saa_core.supervisor import Mode, Supervisor
from saa_core.types import Bearing
from tests.test_logic_template import DT, WAYPOINT, assert_meets_template, own

CAMERA = PinholeCamera()
N_TRACK = 40  # frames of a head-on track (the trigger is at frame 26)
N_AFTER = 200


def fly(params, n_track=N_TRACK, n_after=N_AFTER, yaw=0.0):
    """A head-on track, then nothing in view (the intruder left it); commands per frame."""
    logic = make_logic("envelope", params, CAMERA)
    out = []
    for k in range(n_track + n_after):
        t = k * DT
        b = Bearing(t, 0.01, 0.0) if k < n_track else None
        out.append(logic.step(t, b, own(t, yaw=yaw), WAYPOINT))
    return out


def test_path_reading_is_the_supervisor_frame_by_frame():
    p = SAAParams()
    sup = Supervisor(p, CAMERA)
    for k, cmd in enumerate(fly(p)):
        t = k * DT
        ref = sup.step(t, Bearing(t, 0.01, 0.0) if k < N_TRACK else None, own(t), WAYPOINT)
        assert (cmd.mode, cmd.active, cmd.yaw_rate_rad_s, cmd.pitch_rate_rad_s) == (
            ref.mode,
            ref.active,
            ref.yaw_rate_rad_s,
            ref.pitch_rate_rad_s,
        )
        assert not cmd.returning_after_loss


@pytest.mark.parametrize("after_end", AFTER_END)
def test_every_reading_meets_the_template(after_end):
    p = SAAParams(after_end=after_end, hold_s=3.0)
    cmds = fly(p)
    for k, cmd in enumerate(cmds):
        assert_meets_template(cmd, k * DT)
    modes = [c.mode for c in cmds]
    assert Mode.AVOID in modes
    k_lost = N_TRACK + p.max_missed_frames
    if after_end in ("path", "latched_off"):
        assert modes[k_lost] is Mode.DONE and not cmds[k_lost].active
    else:  # the manoeuvre starts on the frame of the loss
        assert modes[k_lost] is Mode.RETURN and cmds[k_lost].returning_after_loss
        assert not cmds[k_lost - 1].returning_after_loss


def test_hold_flies_zero_rates_for_hold_s_then_hands_over():
    p = SAAParams(after_end="hold", hold_s=3.0)
    cmds = fly(p)
    k_done = N_TRACK + p.max_missed_frames  # the loss
    holding = cmds[k_done : k_done + 30]  # frames 0 .. 2.9 s after the end
    assert all(c.active and c.mode is Mode.RETURN and c.returning_after_loss for c in holding)
    assert all(c.yaw_rate_rad_s == 0.0 and c.pitch_rate_rad_s == 0.0 for c in holding)
    after = cmds[k_done + 30 :]  # from 3.0 s on: the path follower
    assert all(not c.active and c.mode is Mode.IDLE for c in after)


def test_eq17_continues_the_returning_law_after_the_end():
    p = SAAParams(after_end="eq17", return_waypoint_m=3000.0)
    cmds = fly(p, yaw=0.3)  # the host heads 0.3 rad off its waypoint
    k_done = N_TRACK + p.max_missed_frames  # the loss
    for k in range(k_done, len(cmds)):
        t = k * DT
        o = own(t, yaw=0.3)
        *q_d, d_c = return_bearing(WAYPOINT, o.position_ned_m, o.roll_rad, o.pitch_rad, o.yaw_rad)
        want = saturate(*returning_omega(q_d, d_c, o.velocity_body_m_s, p.lambda2_1_s), p)
        assert cmds[k].active and cmds[k].returning_after_loss
        assert cmds[k].yaw_rate_rad_s == pytest.approx(want.yaw_rate_rad_s, abs=1e-12)
        assert cmds[k].pitch_rate_rad_s == pytest.approx(want.pitch_rate_rad_s, abs=1e-12)
    assert any(abs(c.yaw_rate_rad_s) > 1e-3 for c in cmds[k_done + 1 :])  # it really steers


def test_latched_off_never_acts_after_its_first_end():
    p = SAAParams(after_end="latched_off")
    logic = EnvelopeReading(p, CAMERA)
    active = []
    for k in range(3 * (N_TRACK + 10)):
        t = k * DT
        b = Bearing(t, 0.01, 0.0) if (k % (N_TRACK + 10)) < N_TRACK else None
        cmd = logic.step(t, b, own(t), WAYPOINT)
        assert_meets_template(cmd, t)
        active.append(cmd.active)
    first = np.asarray(active[: N_TRACK + 10])
    later = np.asarray(active[N_TRACK + 10 :])
    assert first.any() and not later.any()


def test_a_bad_reading_is_rejected_by_name():
    with pytest.raises(ValueError, match="after_end must be one of path, eq17, hold, latched_off"):
        SAAParams(after_end="circle")
    with pytest.raises(ValueError, match="hold_s"):
        SAAParams(hold_s=-1.0)
    with pytest.raises(ValueError, match="return_waypoint_m"):
        SAAParams(return_waypoint_m=0.0)
    assert math.isfinite(SAAParams().hold_s)
