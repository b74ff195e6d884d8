"""Encounter sampling: geometry drawn at the closest point of approach (CPA), propagated back along straight lines.

For encounter ``i`` of a study with seed ``S`` everything comes from ``SeedSequence(entropy=S, spawn_key=(i,))``
(what ``SeedSequence(S).spawn(n)[i]`` gives), so encounter ``i`` is reproducible on its own, on any worker,
without generating the others. That child spawns two streams: the geometry draws and the flight seed.

Geometry (NED, ``saa_core.conventions``). The host starts at its given position, heading and flight-path angle;
``v_h`` and ``v_i`` are the two inertial velocities, ``v_rel = v_i - v_h`` and ``w`` its horizontal part. The miss
vector at CPA (intruder minus host) is

    m = miss_horizontal_m * n  +  [0, 0, -miss_vertical_m]
    n = [w_e, -w_n] / |w|      (horizontal unit normal to w, on the left of the relative track; for a head-on
                                encounter a positive miss_horizontal_m puts the intruder on the host's right)

and the intruder starts at ``p_i0 = p_h0 + m - v_rel * time_to_cpa_s``. Flying both straight lines, the relative
position is ``m + v_rel (t - t_cpa)``; since ``m_h`` is normal to ``w`` the horizontal CPA is at exactly
``t_cpa`` with horizontal distance ``|miss_horizontal_m|``, and the vertical separation there is
``miss_vertical_m`` (positive: intruder above). Every sampled encounter is a conflict by construction.

Direction of the intruder: either ``relative_heading_rad`` (intruder heading minus host heading) or
``approach_bearing_rad``: the bearing from the host's heading (positive right) from which the intruder closes, the
direction of ``-w``; it is the intruder's bearing throughout for a zero miss distance and its bearing far from the
CPA otherwise. A draw that has no solution (a slow intruder cannot close from that bearing, or ``|w|`` < 0.5 m/s) is
redrawn from the same stream, so it stays reproducible.

Non-threatening encounters: encounter ``i`` is non-threatening when ``floor((i + 1) f) > floor(i f)`` for the
fraction ``f``: an exact share of every block of encounters, decided by the index alone. Their fields are drawn
from ``[non_threatening]`` where it gives them (large miss distances, outside well clear).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np

from saa_core.conventions import remainder_pi
from study.world.flight.vehicle import AircraftInit

if TYPE_CHECKING:  # the study names its sampler (Study.record): a type here, not an import at run time
    from study.mc.studyfile import Study

_MIN_HORIZONTAL_CLOSING_M_S = 0.5
_MAX_REDRAWS = 200


class SamplingError(ValueError):
    """The study's laws keep producing geometries that cannot be built."""


def encounter_seed_sequence(study_seed: int, index: int) -> np.random.SeedSequence:
    return np.random.SeedSequence(entropy=study_seed, spawn_key=(index,))


def is_non_threatening(index: int, fraction: float) -> bool:
    return math.floor((index + 1) * fraction) > math.floor(index * fraction)


def _velocity(speed_m_s: float, heading_rad: float, flight_path_rad: float) -> np.ndarray:
    cg = math.cos(flight_path_rad)
    return speed_m_s * np.array([cg * math.cos(heading_rad), cg * math.sin(heading_rad), -math.sin(flight_path_rad)])


def _intruder_heading_from_bearing(
    v_h: np.ndarray, host_heading_rad: float, bearing_rad: float, horizontal_speed_m_s: float
) -> float | None:
    """Heading that makes the intruder close along ``-w = k u`` (k > 0), ``u`` the approach bearing; None if none.

    ``v_i_h = v_h_h - k u`` and ``|v_i_h| = s`` give ``k^2 - 2 k (v_h_h . u) + |v_h_h|^2 - s^2 = 0``; the larger
    positive root is taken (the faster closure).
    """
    az = host_heading_rad + bearing_rad
    u = np.array([math.cos(az), math.sin(az)])
    vh = v_h[:2]
    b = float(vh @ u)
    disc = b * b - float(vh @ vh) + horizontal_speed_m_s**2
    if disc < 0.0:
        return None
    k = b + math.sqrt(disc)
    if k <= _MIN_HORIZONTAL_CLOSING_M_S:
        return None
    v_ih = vh - k * u
    return math.atan2(v_ih[1], v_ih[0])


def _draw(rng: np.random.Generator, laws: dict[str, Any], key: str, aircraft: str | None = None) -> Any:
    law = laws[key]
    if isinstance(law, dict):  # one law per intruder aircraft type
        law = law[aircraft]
    return law.sample(rng)


def aircraft_init(d: dict[str, Any]) -> AircraftInit:
    """The ``AircraftInit`` of a record's ``host`` or ``intruder`` dict (``AircraftInit.from_record``)."""
    return AircraftInit.from_record(d)


def sample_encounter(study: Study, index: int) -> dict[str, Any]:
    """Encounter ``index`` of ``study`` as a plain JSON-serialisable record (see the module docstring)."""
    if index < 0:
        raise ValueError(f"encounter index must be >= 0, got {index}")
    geometry_ss, flight_ss = encounter_seed_sequence(study.seed, index).spawn(2)
    rng = np.random.default_rng(geometry_ss)
    flight_seed = int(flight_ss.generate_state(1, np.uint32)[0])
    threatening = not is_non_threatening(index, study.non_threatening_fraction)
    laws = dict(study.encounter)
    if not threatening:
        laws.update(study.non_threatening)

    for _ in range(_MAX_REDRAWS):
        record = _try_geometry(study, laws, rng)
        if record is not None:
            break
    else:
        raise SamplingError(
            f"{study.source}: encounter {index}: no buildable geometry in {_MAX_REDRAWS} draws; "
            "check intruder speeds against approach_bearing_rad"
        )
    record.update(
        encounter_index=index,
        threatening=threatening,
        flight_seed=flight_seed,
        duration_s=record["geometry"]["time_to_cpa_s"] + study.duration_after_cpa_s,
        flight={"dynamics": study.dynamics.value, "rejoin_tolerance_m": study.rejoin_tolerance_m},
    )
    return {
        k: record[k]
        for k in (
            "encounter_index",
            "threatening",
            "flight_seed",
            "duration_s",
            "flight",
            "geometry",
            "host",
            "intruder",
        )
    }


def _try_geometry(study: Study, laws: dict[str, Any], rng: np.random.Generator) -> dict[str, Any] | None:
    h = study.host
    host = AircraftInit(
        aircraft=h["aircraft"].sample(rng),
        position_ned_m=tuple(float(p.sample(rng)) for p in h["position_ned_m"]),
        heading_rad=remainder_pi(float(h["heading_rad"].sample(rng))),
        flight_path_rad=float(h["flight_path_rad"].sample(rng)),
        airspeed_m_s=float(h["airspeed_m_s"].sample(rng)),
    )
    t_cpa = float(_draw(rng, laws, "time_to_cpa_s"))
    miss_h = float(_draw(rng, laws, "miss_horizontal_m"))
    miss_v = float(_draw(rng, laws, "miss_vertical_m"))
    intruder_aircraft = _draw(rng, laws, "intruder_aircraft")
    speed_i = float(_draw(rng, laws, "intruder_airspeed_m_s", intruder_aircraft))
    climb_i = float(_draw(rng, laws, "intruder_vertical_rate_m_s"))
    if abs(climb_i) >= 0.5 * speed_i:  # steeper than 30 degrees: not a fixed-wing encounter
        return None
    gamma_i = math.asin(climb_i / speed_i)
    v_h = host.velocity_ned_m_s()
    if "relative_heading_rad" in laws:
        heading_i = remainder_pi(host.heading_rad + float(_draw(rng, laws, "relative_heading_rad")))
    else:
        bearing = float(_draw(rng, laws, "approach_bearing_rad"))
        heading = _intruder_heading_from_bearing(v_h, host.heading_rad, bearing, speed_i * math.cos(gamma_i))
        if heading is None:
            return None
        heading_i = remainder_pi(heading)
    v_i = _velocity(speed_i, heading_i, gamma_i)
    v_rel = v_i - v_h
    w = v_rel[:2]
    w_norm = float(np.hypot(w[0], w[1]))
    if w_norm < _MIN_HORIZONTAL_CLOSING_M_S:
        return None
    n = np.array([w[1], -w[0]]) / w_norm
    miss = np.array([miss_h * n[0], miss_h * n[1], -miss_v])
    p_h0 = np.array(host.position_ned_m)
    p_i0 = p_h0 + miss - v_rel * t_cpa
    intruder = AircraftInit(intruder_aircraft, tuple(float(x) for x in p_i0), heading_i, gamma_i, speed_i)
    r0 = p_i0 - p_h0
    geometry = {
        "miss_horizontal_m": miss_h,
        "miss_vertical_m": miss_v,
        "time_to_cpa_s": t_cpa,
        "relative_heading_rad": remainder_pi(heading_i - host.heading_rad),
        "approach_bearing_rad": remainder_pi(math.atan2(-w[1], -w[0]) - host.heading_rad),
        "intruder_aircraft": intruder_aircraft,
        "intruder_airspeed_m_s": speed_i,
        "intruder_vertical_rate_m_s": climb_i,
        "host_airspeed_m_s": host.airspeed_m_s,
        "horizontal_closing_speed_m_s": w_norm,
        "initial_range_m": float(np.linalg.norm(r0)),
        "initial_bearing_rad": remainder_pi(math.atan2(r0[1], r0[0]) - host.heading_rad),
    }
    return {"geometry": geometry, "host": host.to_record(), "intruder": intruder.to_record()}


def sample_encounters(study: Study, n: int | None = None, start: int = 0) -> list[dict[str, Any]]:
    """Encounters ``start .. start + n - 1`` (default: all of the study)."""
    n = study.n_encounters - start if n is None else n
    return [sample_encounter(study, i) for i in range(start, start + n)]
