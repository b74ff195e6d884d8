"""The flight function of a study: ``fly(record, arm, seed) -> metrics`` for one encounter and one arm.

``record`` is an encounter from ``study.mc.sampling`` (plain dict), ``arm`` one of ``study.mc.arms`` and ``seed``
the encounter's flight seed (the same for every arm: paired comparison). The encounter is turned into a
``study.encounter.scenario.Scenario`` and flown by the one closed-loop engine,
``study.encounter.engine.run_encounter``, with the flight model of ``record["flight"]["dynamics"]`` ("jsbsim"
6-DOF, or "kinematic", the paper's reference model).
It returns the engine's metrics. A diverged aircraft raises ``AircraftDiverged`` so that the runner stores the run
as failed with its reason.

Stress options reach the scenario from the arm's overrides (docs/stress-options.md): ``saa.logic``,
``saa.roll_compensation``, ``saa.range_oracle`` (pipeline choices, not SAA parameters), ``autopilot.*``,
``intruder.*`` (behaviour and its parameters), ``atmosphere.*`` (wind, turbulence) and every ``sensor.*`` field.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from saa_core.params import SAAParams
from study.encounter.engine import Outcome, run_encounter
from study.encounter.metrics import METRIC_NAMES
from study.encounter.scenario import build_scenario
from study.mc.arms import PIPELINE_KEYS, split_overrides
from study.world.flight.track_follower import TimedTrack
from study.world.flight.vehicle import AircraftInit, FlightModel

# Every metric fly() returns (the fields of study.encounter.metrics.Metrics); the runner stores them all.
METRICS = METRIC_NAMES


def saa_params(arm: dict[str, Any]):
    """``SAAParams`` of an arm: the defaults with the arm's ``saa.*`` overrides, at the arm's frame rate."""
    groups = split_overrides(arm.get("overrides", {}))
    saa = {k: v for k, v in groups["saa"].items() if k not in PIPELINE_KEYS}
    saa["saa_rate_hz"] = groups["sensor"].get("frame_rate_hz", SAAParams().saa_rate_hz)
    return dataclasses.replace(SAAParams(), **saa)


def encounter_scenario(record: dict[str, Any], arm: dict[str, Any], seed: int):
    """The ``Scenario`` that flies this encounter under this arm (``study.encounter.scenario.build_scenario``)."""
    groups = split_overrides(arm.get("overrides", {}))
    flight = record.get("flight", {})
    host, intruder = AircraftInit.from_record(record["host"]), AircraftInit.from_record(record["intruder"])
    label = arm.get("name", arm.get("arm_id"))
    intruder_options = dict(groups["intruder"])
    if "maneuver_before_cpa_s" in intruder_options:  # a study-only key: timed from this encounter's CPA
        lead_s = float(intruder_options.pop("maneuver_before_cpa_s"))
        intruder_options["maneuver_start_s"] = max(0.0, float(record["geometry"]["time_to_cpa_s"]) - lead_s)
    if "intruder_span_m" in record:  # an encounter set's GA intruder (study.mc.encounter_study)
        intruder_options["span_m"] = float(record["intruder_span_m"])
    options = {**groups, "intruder": intruder_options, "saa": {**groups["saa"], "enabled": bool(arm["saa_enabled"])}}
    extra = {}
    if "physics_rate_hz" in flight:
        extra["physics_rate_hz"] = float(flight["physics_rate_hz"])
    if "origin" in flight:
        extra["origin"] = tuple(float(x) for x in flight["origin"])
    return build_scenario(
        f"arm {label!r}",
        name=f"encounter {record['encounter_index']} / {label}",
        host=host,
        intruder=intruder,
        duration_s=float(record["duration_s"]),
        options=options,
        dynamics=FlightModel(flight.get("dynamics", FlightModel.KINEMATIC)),
        seed=int(seed),
        rejoin_tolerance_m=float(flight.get("rejoin_tolerance_m", 10.0)),
        **extra,
    )


def intruder_track(record: dict[str, Any]):
    """The ``TimedTrack`` the intruder of an encounter-set record follows (None: it flies its behaviour)."""
    if "track" not in record:
        return None

    t = record["track"]
    return TimedTrack(np.asarray(t["t_s"], float), np.asarray(t["position_ned_m"], float))


def run(record: dict[str, Any], arm: dict[str, Any], seed: int, metrics_only: bool = False):
    """The ``EncounterResult`` of one encounter under one arm (what ``fly`` and a re-fly both fly; ``metrics_only``:
    log only what the metrics read, as a study run does)."""
    return run_encounter(
        encounter_scenario(record, arm, seed),
        seed=seed,
        intruder_track=intruder_track(record),
        metrics_only=metrics_only,
    )


def fly(record: dict[str, Any], arm: dict[str, Any], seed: int) -> dict[str, Any]:
    result = run(record, arm, seed, metrics_only=True)  # a re-fly logs all
    if result.outcome is Outcome.DIVERGED:
        raise result.failure
    return result.metrics.as_dict()
