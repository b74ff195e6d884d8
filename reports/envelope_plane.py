"""Envelope evolution in the bearing plane (paper Figure 16), plus the envelope size against time.

Left: snapshots ``L1 .. Ln`` of the envelope (circle O, and the half-ellipse S when active) rebuilt from the log,
each with its nearest boundary point ``q_n``; the intruder bearing ``q`` over time (dashed, the estimate the
envelope is centred on; dotted grey, the true bearing); the forward direction ``[0, 0]``; the camera's field of
view. Azimuth positive right, elevation positive up, degrees. Right: radius ``r`` and semi-major axis ``a`` over
time against the trigger threshold ``r_th``, avoidance shaded.
"""

from __future__ import annotations

import math

import numpy as np

from reports import style
from reports.logdata import envelope_shape_at, envelope_snapshots, envelope_valid, fov_half_angles_rad, fov_outline_rad
from reports.timeseries import shade_avoidance

LABEL_OFFSETS = ((4, 4), (4, -11), (-16, 4), (-16, -11), (4, 12), (-16, 12), (4, -19))
SNAPSHOT_COLOURS = ("#1b9e77", "#d95f02", "#7570b3", "#e7298a", "#66a61e", "#e6ab02", "#a6761d")


@style.styled
def envelope_figure(result, n_snapshots: int = 5):
    """The figure; lines carry gids ``envelope_L1`` .., ``q_track``, ``true_bearing``, ``fov``, ``forward``."""
    fig = style.new_figure(
        f"{getattr(result.scenario, 'name', 'encounter')}: envelope evolution in the azimuth/elevation plane"
    )
    plane, size = fig.subplots(1, 2, width_ratios=(2.1, 1.0))
    log = result.log
    draw_envelope_plane(plane, result, n_snapshots)
    draw_envelope_size(size, result)
    if not np.any(envelope_valid(log)):
        plane.text(
            0.5,
            0.5,
            "no envelope in this run (SAA off or intruder never detected)",
            transform=plane.transAxes,
            ha="center",
            va="center",
            fontsize=10,
            color="0.3",
        )
    return fig


def draw_envelope_plane(ax, result, n_snapshots: int = 5, legend_size: float = 7) -> None:
    """Snapshots, q track, forward direction and field of view into ``ax`` (the left panel)."""
    log = result.log
    fov = style.deg(fov_outline_rad(result.scenario))
    ax.plot(fov[:, 0], fov[:, 1], color="0.25", lw=1.0, label="camera field of view (image border)", gid="fov")
    true_q = style.deg(np.asarray(log.true_bearing_rad, dtype=float))
    ax.plot(true_q[:, 0], true_q[:, 1], ":", color="0.55", lw=1.0, label="true intruder bearing", gid="true_bearing")
    q = style.deg(np.asarray(log.envelope_centre_rad, dtype=float))
    ax.plot(q[:, 0], q[:, 1], "--", color="k", lw=1.2, label="intruder bearing q (estimate)", gid="q_track")
    for j, snap in enumerate(envelope_snapshots(log, n_snapshots)):
        shape = envelope_shape_at(log, snap.index)
        colour = SNAPSHOT_COLOURS[j % len(SNAPSHOT_COLOURS)]
        edge = style.deg(shape.boundary_polyline(240))
        inside = "in" if shape.contains((0.0, 0.0)) else "out"
        name = f"L{j + 1}"
        kind = "O u S" if shape.has_ellipse else "O"
        ax.plot(
            edge[:, 0],
            edge[:, 1],
            color=colour,
            lw=1.8,
            gid=f"envelope_{name}",
            label=f"{name}  t = {snap.t_s:.1f} s, {snap.label} ({kind}; [0,0] {inside})",
        )
        ax.fill(edge[:, 0], edge[:, 1], color=colour, alpha=0.04)
        centre = style.deg(shape.centre_rad)
        ax.plot([centre[0]], [centre[1]], "o", color=colour, ms=3)
        ax.annotate(
            name,
            centre,
            textcoords="offset points",
            xytext=LABEL_OFFSETS[j % len(LABEL_OFFSETS)],
            color=colour,
            fontsize=8,
            fontweight="bold",
        )
        qn = log.nearest_point_rad[snap.index]
        if np.all(np.isfinite(qn)):
            qn_deg = style.deg(np.asarray(qn, dtype=float))
            ax.plot([qn_deg[0]], [qn_deg[1]], "x", color=colour, ms=6, mew=1.5)
    ax.plot([0.0], [0.0], "+", color="k", ms=14, mew=2.0, label="forward direction [0, 0]", gid="forward")
    ax.plot([], [], "x", color="0.3", label="nearest boundary point q_n")
    hfov, vfov = fov_half_angles_rad(result.scenario)
    half_w, half_h = math.degrees(hfov), math.degrees(vfov)
    ax.set_xlim(-1.15 * half_w, 1.15 * half_w)
    ax.set_ylim(-1.25 * half_h, 1.25 * half_h)
    ax.set_aspect("equal", adjustable="box")
    ax.set_xlabel("azimuth (deg, positive right)")
    ax.set_ylabel("elevation (deg, positive up)")
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.13), ncols=2, fontsize=legend_size)


def draw_envelope_size(ax, result) -> None:
    log = result.log
    shade_avoidance(ax, log)
    ax.plot(
        log.t_s,
        style.deg(np.asarray(log.envelope_radius_rad, dtype=float)),
        color="k",
        lw=1.5,
        label="radius r",
        gid="radius",
    )
    ax.plot(
        log.t_s,
        style.deg(np.asarray(log.envelope_a_rad, dtype=float)),
        "--",
        color="#7570b3",
        lw=1.2,
        label="semi-major axis a of S",
    )
    r_th = getattr(getattr(result.scenario, "saa", None), "r_th_rad", None)
    if r_th is not None:
        ax.axhline(
            math.degrees(r_th),
            color=style.NMAC_COLOUR,
            ls="-.",
            lw=1.0,
            label=f"trigger threshold r_th = {math.degrees(r_th):.1f} deg",
        )
    ax.set_xlabel("time (s)")
    ax.set_ylabel("envelope size (deg)")
    ax.set_title("envelope size", fontsize=9)
    ax.legend(loc="upper left", fontsize=7)
