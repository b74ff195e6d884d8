"""The flight function of a study: ``fly(record, arm, seed) -> metrics`` for one encounter and one arm.

``record`` is an encounter from ``study.mc.sampling`` (plain dict), ``arm`` one of ``study.mc.arms`` and ``seed``
the encounter's flight seed (the same for every arm: paired comparison). The encounter is turned into a
``study.encounter.scenario.Scenario`` and flown by the one closed-loop engine,
``study.encounter.engine.run_encounter``, with the
flight model of ``record["flight"]["dynamics"]`` ("jsbsim" 6-DOF, or "kinematic", the paper's reference model).
It returns the engine's metrics. A diverged aircraft raises ``AircraftDiverged`` so that the runner stores the run
as failed with its reason.

Stress options reach the scenario from the arm's overrides (docs/stress-options.md): ``saa.logic``,
``saa.roll_compensation``, ``saa.range_oracle`` (pipeline choices, not SAA parameters), ``autopilot.*``,
``intruder.*`` (behaviour and its parameters), ``atmosphere.*`` (wind, turbulence) and every ``sensor.*`` field.
"""

from __future__ import annotations

import dataclasses
from typing import Any

from study.mc.arms import PIPELINE_KEYS, split_overrides
from study.mc.sampling import aircraft_init
from study.world.vehicle import wing_span_m

# Every metric fly() returns; the runner stores them all (main ones as columns, see study.mc.store).
METRICS = (
    "min_separation_m", "t_min_s", "horizontal_sep_m", "vertical_sep_m", "nmac", "lowc", "maneuvered",
    "avoid_start_s", "avoid_stop_s", "n_avoid_intervals", "n_switches", "max_path_deviation_m", "time_to_rejoin_s",
    "outcome", "flown_s",
    # assumption-violation metrics: how far the flight departed from the paper's model (study.encounter.engine)
    "max_roll_rad", "max_sideslip_rad", "airspeed_excursion_m_s", "rate_error_rms_rad_s", "rate_error_max_rad_s",
    "pitch_rate_error_rms_rad_s", "yaw_rate_error_rms_rad_s",
)


def saa_params(arm: dict[str, Any]):
    """``SAAParams`` of an arm: the defaults with the arm's ``saa.*`` overrides (the SAA runs at the frame rate)."""
    from saa_core.params import SAAParams

    groups = split_overrides(arm.get("overrides", {}))
    saa = {k: v for k, v in groups["saa"].items() if k not in PIPELINE_KEYS}
    if "frame_rate_hz" in groups["sensor"]:
        saa["saa_rate_hz"] = groups["sensor"]["frame_rate_hz"]
    return dataclasses.replace(SAAParams(), **saa)


def encounter_scenario(record: dict[str, Any], arm: dict[str, Any], seed: int):
    """The ``Scenario`` that flies this encounter under this arm."""
    from study.encounter.scenario import Scenario, atmosphere_from_mapping, maneuver_from_mapping
    from study.world.sensor import SensorParams

    groups = split_overrides(arm.get("overrides", {}))
    flight = record.get("flight", {})
    host, intruder = aircraft_init(record["host"]), aircraft_init(record["intruder"])
    where = f"arm {arm.get('name', arm.get('arm_id'))!r}"
    pipeline = groups["saa"]
    intruder_options = dict(groups["intruder"])
    if "maneuver_before_cpa_s" in intruder_options:  # a study-only key: timed from this encounter's CPA
        lead_s = float(intruder_options.pop("maneuver_before_cpa_s"))
        intruder_options["maneuver_start_s"] = max(0.0, float(record["geometry"]["time_to_cpa_s"]) - lead_s)
    return Scenario(
        name=f"encounter {record['encounter_index']} / {arm.get('name', arm.get('arm_id'))}",
        source="<study>",
        duration_s=float(record["duration_s"]),
        dynamics=flight.get("dynamics", "kinematic"),
        physics_rate_hz=120.0,
        seed=int(seed),
        origin_lat_deg=47.0,
        origin_lon_deg=8.0,
        origin_height_m=0.0,
        host=host,
        intruder=intruder,
        intruder_span_m=wing_span_m(intruder.aircraft),
        intruder_behaviour=intruder_options.get("behaviour", "straight"),
        saa_enabled=bool(arm["saa_enabled"]),
        saa=saa_params(arm),
        sensor=SensorParams.from_mapping(groups["sensor"]),
        turn_mode=groups["autopilot"].get("turn_mode", "skid"),
        airspeed_hold=bool(groups["autopilot"].get("airspeed_hold", True)),
        rejoin_tolerance_m=float(flight.get("rejoin_tolerance_m", 10.0)),
        intruder_maneuver=maneuver_from_mapping(f"{where}: intruder", intruder_options),
        atmosphere=atmosphere_from_mapping(where, groups["atmosphere"]),
        logic=pipeline.get("logic", "envelope"),
        roll_compensation=bool(pipeline.get("roll_compensation", False)),
        range_oracle=bool(pipeline.get("range_oracle", False)),
    )


def fly(record: dict[str, Any], arm: dict[str, Any], seed: int) -> dict[str, Any]:
    from study.encounter.engine import Outcome, run_encounter

    result = run_encounter(encounter_scenario(record, arm, seed), seed=seed)
    if result.outcome is Outcome.DIVERGED:
        raise result.failure
    return {key: result.metrics[key] for key in METRICS} | {
        k: v for k, v in result.metrics.items() if k not in METRICS
    }
