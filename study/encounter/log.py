"""The log of one encounter: every signal at the SAA rate, one row per camera frame, and its time-series columns.

``EncounterLog`` is the one record of what an encounter flew. Each field that belongs in the time-series export
(``study.mc.refly.timeseries``) says so in its metadata: a 1-D signal keeps its own name, a vector names its
components (units in the names; bearings in the (azimuth, elevation) plane of docs/conventions.md), so the export's
columns are generated from here and never listed again.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np

_NAN = math.nan


@dataclass(frozen=True)
class Signal:
    """One per-frame signal of the log as the engine's recorders write it: the shape of one frame's value (its
    component count), its dtype, the value of a frame that logs none, and whether the metrics read it (the
    metrics-only recorder of a Monte Carlo run logs only those)."""

    shape: tuple[int, ...]
    dtype: type
    fill: object
    metrics: bool

    def empty_row(self):
        """One frame's value of a frame that logged none: ``fill``, or a tuple of it for a vector."""
        return (self.fill,) * self.shape[0] if self.shape else self.fill


def series(*components: str, text: bool = False):
    """Field metadata: exported as one column (no ``components``) or one column per named component."""
    return {"series": tuple(components), "text": text}


def _signal(
    *components: str,
    dtype: type = float,
    fill: object = _NAN,
    metrics: bool = False,
    exported: bool = True,
    default=dataclasses.MISSING,
):
    """A per-frame signal: ``components`` name a vector's columns (and give its shape); ``exported``: a column of
    the time-series export; ``default``: a signal older hand-made logs may lack."""
    meta = dict(series(*components)) if exported else {}
    meta["signal"] = Signal((len(components),) if components else (), dtype, fill, metrics)
    return field(default=default, metadata=meta)


@dataclass
class EncounterLog:
    """Every signal at the SAA rate, as arrays (one row per camera frame)."""

    t_s: np.ndarray = _signal(metrics=True)
    host_position_ned_m: np.ndarray = _signal("host_north_m", "host_east_m", "host_down_m", metrics=True)
    intruder_position_ned_m: np.ndarray = _signal(
        "intruder_north_m", "intruder_east_m", "intruder_down_m", metrics=True
    )
    host_euler_rad: np.ndarray = _signal("host_roll_rad", "host_pitch_rad", "host_yaw_rad", metrics=True)
    host_rates_rad_s: np.ndarray = _signal("host_p_rad_s", "host_q_rad_s", "host_r_rad_s", metrics=True)
    host_airspeed_m_s: np.ndarray = _signal(metrics=True)
    host_alpha_rad: np.ndarray = _signal()
    host_beta_rad: np.ndarray = _signal(metrics=True)
    intruder_euler_rad: np.ndarray = _signal("intruder_roll_rad", "intruder_pitch_rad", "intruder_yaw_rad")
    # azimuth, elevation of the intruder from the exact geometry
    true_bearing_rad: np.ndarray = _signal("true_azimuth_rad", "true_elevation_rad")
    # delivered detection; NaN when none
    detection_px: np.ndarray = _signal("detection_u_px", "detection_v_px", metrics=True)
    # the delivered detection was a false alarm (ground truth, logging only)
    detection_false: np.ndarray = _signal(dtype=bool, fill=False, metrics=True)
    mode: list[str] = field(metadata=series(text=True))  # the supervisor's mode per frame ("OFF" without one)
    saa_active: np.ndarray = _signal(dtype=bool, fill=False, metrics=True)
    # flown pitch and yaw rate commands
    command_rad_s: np.ndarray = _signal("command_pitch_rate_rad_s", "command_yaw_rate_rad_s", metrics=True)
    # what the supervisor asked for (0 when inactive)
    saa_command_rad_s: np.ndarray = _signal("saa_pitch_rate_command_rad_s", "saa_yaw_rate_command_rad_s", fill=0.0)
    envelope_centre_rad: np.ndarray = _signal("envelope_centre_azimuth_rad", "envelope_centre_elevation_rad")  # q
    envelope_q_dot_rad_s: np.ndarray = _signal("envelope_q_dot_azimuth_rad_s", "envelope_q_dot_elevation_rad_s")
    envelope_radius_rad: np.ndarray = _signal()
    envelope_a_rad: np.ndarray = _signal()
    envelope_b_rad: np.ndarray = _signal()
    envelope_ellipse: np.ndarray = _signal(dtype=bool, fill=False)
    forward_in_envelope: np.ndarray = _signal(dtype=bool, fill=False)
    nearest_point_rad: np.ndarray = _signal("nearest_point_azimuth_rad", "nearest_point_elevation_rad")  # q_n
    de_dt_hat_rad_s: np.ndarray = _signal("de_dt_hat_azimuth_rad_s", "de_dt_hat_elevation_rad_s")
    surfaces: dict[str, np.ndarray]  # elevator/aileron/rudder/throttle positions where the vehicle reports them
    path_origin_ned_m: np.ndarray
    path_direction_ned: np.ndarray
    # Stress-option signals, not in the time-series export (defaults keep hand-made logs valid).
    # azimuth, elevation handed to the SAA (after de-rotation); NaN: none
    saa_bearing_rad: np.ndarray | None = _signal("azimuth_rad", "elevation_rad", exported=False, default=None)
    # true range handed to the SAA (range oracle); NaN when off
    oracle_range_m: np.ndarray | None = _signal(exported=False, default=None)
    # the intruder's pitch and yaw rate commands; NaN: line hold
    intruder_command_rad_s: np.ndarray | None = _signal(
        "pitch_rate_rad_s", "yaw_rate_rad_s", exported=False, default=None
    )
    # active in a manoeuvre after the SAA ended (saa_core.readings)
    saa_after_loss: np.ndarray | None = _signal(dtype=bool, fill=False, metrics=True, exported=False, default=None)
    wind_ned_m_s: np.ndarray = field(default_factory=lambda: np.zeros(3))  # steady wind the paths drift with
    path_waypoints_ned_m: np.ndarray | None = None  # a waypoint host's planned polyline (None: the straight line)


def signals() -> dict[str, Signal]:
    """The per-frame signals of ``EncounterLog`` (field -> ``Signal``), in field order: the one list the engine's
    recorders derive from."""
    return {f.name: f.metadata["signal"] for f in dataclasses.fields(EncounterLog) if "signal" in f.metadata}


def series_fields() -> tuple[list[str], dict[str, tuple[str, ...]], list[str]]:
    """The exported fields of ``EncounterLog``: 1-D numeric signals, vectors (field -> component columns) and text
    signals, each in field order."""
    scalars, vectors, texts = [], {}, []
    for f in dataclasses.fields(EncounterLog):
        meta = f.metadata
        if "series" not in meta:
            continue
        if meta["text"]:
            texts.append(f.name)
        elif meta["series"]:
            vectors[f.name] = meta["series"]
        else:
            scalars.append(f.name)
    return scalars, vectors, texts
