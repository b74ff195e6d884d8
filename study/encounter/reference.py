"""The paper's validation set-up as encounters: the kinematic reference scenario and its two reference geometries.

The encounters are flown by ``study.encounter.engine`` like any other; ``study.world.flight.kinematic`` is the flight
model.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from saa_core.params import SAAParams
from study.encounter.scenario import build_scenario
from study.world.flight.vehicle import AircraftInit, FlightModel, wing_span_m

# --- Reference scenario ---------------------------------------------------------------------------------------


def reference_scenario(
    host: AircraftInit,
    intruder: AircraftInit,
    params: SAAParams | None = None,
    duration_s: float = 80.0,
    max_detection_range_m: float = math.inf,
):
    """The paper's validation set-up as a ``Scenario`` for ``study.encounter.engine``: kinematic aircraft, an ideal
    camera (no noise, every in-view target detected out to ``max_detection_range_m``) at the SAA rate of
    ``params``."""
    params = SAAParams() if params is None else params
    sensor = {
        "frame_rate_hz": params.saa_rate_hz,
        "pixel_noise_px": 0.0,
        "detection_p50_px": 0.0,
        "detection_scale_px": 0.0,
        "max_detection_range_m": max_detection_range_m,
    }
    return build_scenario(
        "study.encounter.reference",
        name="kinematic reference",
        host=host,
        intruder=intruder,
        duration_s=duration_s,
        options={"saa": dataclasses.asdict(params), "sensor": sensor, "intruder": {"span_m": wing_span_m("kinematic")}},
        dynamics=FlightModel.KINEMATIC,
        physics_rate_hz=100.0,
        seed=0,
    )


# --- Reference encounters -------------------------------------------------------------------------------------

REFERENCE_SPEED_M_S = 20.0  # the paper's simulations
REFERENCE_ALTITUDE_M = 100.0


def head_on_reference(range_m: float = 1400.0) -> tuple[AircraftInit, AircraftInit]:
    """Host north, intruder south on the same line and altitude, ``range_m`` apart: collision at range/40 s."""
    z = -REFERENCE_ALTITUDE_M
    host = AircraftInit("kinematic", (0.0, 0.0, z), 0.0, 0.0, REFERENCE_SPEED_M_S)
    intruder = AircraftInit("kinematic", (range_m, 0.0, z), math.pi, 0.0, REFERENCE_SPEED_M_S)
    return host, intruder


def crossing_reference(
    t_collision_s: float = 40.0,
    crossing_angle_rad: float = math.pi / 2,
    intruder_flight_path_rad: float = math.radians(-3.0),
) -> tuple[AircraftInit, AircraftInit]:
    """Host north; the intruder comes from the right, crossing at ``crossing_angle_rad`` (course difference),
    descending at ``intruder_flight_path_rad`` from above, so both reach one point at ``t_collision_s``."""
    z = -REFERENCE_ALTITUDE_M
    v = REFERENCE_SPEED_M_S
    host = AircraftInit("kinematic", (0.0, 0.0, z), 0.0, 0.0, v)
    meet = np.array([v * t_collision_s, 0.0, z])
    heading = -crossing_angle_rad  # from the right (east) for a positive angle
    intruder_probe = AircraftInit("kinematic", (0.0, 0.0, 0.0), heading, intruder_flight_path_rad, v)
    start = meet - intruder_probe.velocity_ned_m_s() * t_collision_s
    intruder = AircraftInit("kinematic", tuple(float(c) for c in start), heading, intruder_flight_path_rad, v)
    return host, intruder
