"""Study arms: named sets of dotted parameter overrides, flown on the same encounters and seeds (paired).

Arm 0 is always ``unequipped`` (SAA off). The equipped arms come from, in this order:

    [saa] / [sensor] / [autopilot] / [intruder] / [atmosphere]   base overrides, applied to every equipped arm
    [[arm]]                          explicit arms:  name = "paper", overrides = {"saa.r0_rad" = 0.1}
    [sweep]                          mode = "grid":   cartesian product of the lists in [sweep.parameters]
                                     mode = "sample": n_arms draws of the distributions in [sweep.parameters]

With none of ``[[arm]]`` and ``[sweep]`` there is one equipped arm, ``equipped``, with the base overrides.
An arm is a plain dict ``{"arm_id", "name", "saa_enabled", "overrides"}`` (JSON-serialisable).
"""

from __future__ import annotations

import dataclasses
import itertools
import math
from collections.abc import Callable
from typing import Any

import numpy as np

from study.mc.distributions import DistributionError, parse_distribution

UNEQUIPPED = "unequipped"
_SWEEP_SEED_KEY = 2**40  # spawn key of the sweep's random stream; encounter keys are the indices (< 1e7)


def _positive(x: Any) -> bool:
    return _real(x) and x > 0.0


def _non_negative(x: Any) -> bool:
    return _real(x) and x >= 0.0


def _real(x: Any) -> bool:
    return isinstance(x, int | float) and not isinstance(x, bool) and math.isfinite(x)


def _bool(x: Any) -> bool:
    return isinstance(x, bool)


def _in(low: float, high: float) -> Callable[[Any], bool]:
    return lambda x: _real(x) and low <= x <= high


def _one_of(*allowed: str) -> tuple[Callable[[Any], bool], str]:
    return (lambda x: x in allowed), " or ".join(f'"{a}"' for a in allowed)


def _ranged(table: dict) -> dict[str, tuple[Callable[[Any], bool], str]]:
    return {k: (_in(r.low, r.high), f"a number in {r.low:g} .. {r.high:g}") for k, r in table.items()}


def _stress_parameters() -> dict[str, tuple[Callable[[Any], bool], str]]:
    """Stress options (docs/stress-options.md): the scenario loader's names, allowed values and ranges."""
    from study.encounter.intruder import BEHAVIOURS, PURSUIT_LAWS
    from study.encounter.scenario import ATMOSPHERE_FIELDS, LOGICS, MANEUVER_FIELDS, TURBULENCE

    out = {
        "saa.logic": _one_of(*LOGICS),
        "saa.roll_compensation": (_bool, "true or false"),
        "saa.range_oracle": (_bool, "true or false"),
        "autopilot.airspeed_hold": (_bool, "true or false"),
        "intruder.behaviour": _one_of(*BEHAVIOURS),
        "intruder.pursuit_law": _one_of(*PURSUIT_LAWS),
        "atmosphere.turbulence": _one_of(*TURBULENCE),
    }
    out |= {f"intruder.{k}": v for k, v in _ranged(MANEUVER_FIELDS).items()}
    # Study only: start the manoeuvre this long before the encounter's sampled closest approach (so that the
    # intruder manoeuvres during the avoidance, and the conflict is not simply removed long before it).
    out["intruder.maneuver_before_cpa_s"] = (_in(0.0, 3600.0), "a number in 0 .. 3600 (s)")
    out |= {f"atmosphere.{k}": v for k, v in _ranged(ATMOSPHERE_FIELDS).items()}
    return out


def _field_parameters(group: str, cls, number_check=None) -> dict[str, tuple[Callable[[Any], bool], str]]:
    """Every field of the parameter dataclass ``cls`` as ``group.*``: the type is checked here, the range by
    ``cls`` itself when the arm is built. ``number_check(name)`` picks the check for a float field."""
    out: dict[str, tuple[Callable[[Any], bool], str]] = {}
    for f in dataclasses.fields(cls):
        if f.type in ("bool", bool):
            out[f"{group}.{f.name}"] = (_bool, "true or false")
        elif f.type in ("int", int):
            out[f"{group}.{f.name}"] = (lambda x: isinstance(x, int) and not isinstance(x, bool), "an integer")
        else:
            out[f"{group}.{f.name}"] = ((number_check(f.name) if number_check else _real), "a number")
    return out


def _sensor_parameters() -> dict[str, tuple[Callable[[Any], bool], str]]:
    """Every ``SensorParams`` field (and ``preset``, ``hfov_deg``, ``vfov_deg``) as ``sensor.*``; the type here,
    the range by ``SensorParams`` itself (``_check_combination``)."""
    from study.world.sensor_params import PRESETS, SensorParams

    out = _field_parameters("sensor", SensorParams, lambda name: _real if name in _SIGNED_SENSOR else _non_negative)
    out["sensor.hfov_deg"] = (_positive, "a number > 0")
    out["sensor.vfov_deg"] = (_positive, "a number > 0")
    out["sensor.preset"] = _one_of(*PRESETS)
    return out


_SIGNED_SENSOR = ("k1", "k2", "p1", "p2", "k3")

# Every parameter a study may override: dotted name -> (check, what is allowed). Units are in the names.
PARAMETERS: dict[str, tuple[Callable[[Any], bool], str]] = {
    "saa.r0_rad": (_positive, "a number > 0"),
    "saa.r_th_rad": (_positive, "a number > 0"),
    "saa.eps0_rad": (_non_negative, "a number >= 0"),
    "saa.eps1_rad_s": (_positive, "a number > 0"),
    "saa.alpha_s": (_non_negative, "a number >= 0"),
    "saa.lambda1_1_s": (_positive, "a number > 0 (1/s)"),
    "saa.lambda2_1_s": (_positive, "a number > 0 (1/s)"),
    "saa.d_min_m": (_positive, "a number > 0"),
    "sensor.pixel_noise_px": (_non_negative, "a number >= 0"),
    "sensor.max_detection_range_m": (_positive, "a number > 0"),
    "sensor.false_alarm_rate_per_frame": (_non_negative, "a number >= 0"),
    "sensor.latency_s": (_non_negative, "a number >= 0"),
    "sensor.frame_rate_hz": (_positive, "a number > 0"),
    "sensor.dropout_probability": (_in(0.0, 1.0), "a number in 0 .. 1"),
    "sensor.false_alarm_override_probability": (_in(0.0, 1.0), "a number in 0 .. 1"),
    "autopilot.turn_mode": (lambda x: x in ("skid", "bank"), '"skid" or "bank"'),
}
def _saa_parameters() -> dict[str, tuple[Callable[[Any], bool], str]]:
    """Every ``SAAParams`` field as ``saa.*``: the type here, the range by ``SAAParams`` itself."""
    from saa_core.params import SAAParams

    return _field_parameters("saa", SAAParams)


PARAMETERS = {**_saa_parameters(), **_sensor_parameters(), **PARAMETERS, **_stress_parameters()}
GROUPS = ("saa", "sensor", "autopilot", "intruder", "atmosphere")
WORLD_GROUPS = ("autopilot", "intruder", "atmosphere")  # what changes the flight, not the equipment


# Short names accepted in study files for the SAAParams fields (the paper's symbols).
ALIASES = {"saa.lambda1": "saa.lambda1_1_s", "saa.lambda2": "saa.lambda2_1_s",
           "sensor.max_range_m": "sensor.max_detection_range_m"}
# What the kinematic reference (zero roll, rates flown exactly, no autopilot) cannot represent; the camera
# sensor model runs the same with either flight model.
NOT_KINEMATIC = ("autopilot.turn_mode", "autopilot.airspeed_hold")


def kinematic_problems(overrides: dict[str, Any]) -> list[str]:
    """The overrides of an arm the kinematic reference cannot fly: the autopilot ones, and turbulence."""
    bad = [name for name in overrides if name in NOT_KINEMATIC]
    if overrides.get("atmosphere.turbulence", "none") != "none":
        bad.append("atmosphere.turbulence")
    return sorted(bad)


def _flatten(prefix: str, table: dict[str, Any]) -> dict[str, Any]:
    """``{"saa": {"r0_rad": 1}}`` and ``{"saa.r0_rad": 1}`` both become ``{"saa.r0_rad": 1}``."""
    out: dict[str, Any] = {}
    for key, value in table.items():
        name = f"{prefix}.{key}" if prefix else key
        if isinstance(value, dict) and "dist" not in value:
            out.update(_flatten(name, value))
        else:
            out[name] = value
    return out


def check_override(where: str, name: str, value: Any) -> Any:
    """Validate one override; raises ValueError naming ``where`` (file and field) and what is allowed."""
    name = ALIASES.get(name, name)
    if name not in PARAMETERS:
        raise ValueError(f"{where}: unknown parameter {name!r}; allowed: {', '.join(PARAMETERS)}")
    check, allowed = PARAMETERS[name]
    if not check(value):
        raise ValueError(f"{where}: {name} = {value!r} is not allowed; it must be {allowed}")
    if isinstance(value, bool) or name in _INTEGER_PARAMETERS:
        return value
    return float(value) if isinstance(value, int | float) else value


_INTEGER_PARAMETERS = ("sensor.width_px", "sensor.height_px")


def _check_overrides(where: str, overrides: dict[str, Any]) -> dict[str, Any]:
    return {ALIASES.get(name, name): check_override(f"{where} {name}", name, v) for name, v in overrides.items()}


# [saa] keys that choose the onboard pipeline rather than tune it (not SAAParams fields; see study.encounter.scenario).
PIPELINE_KEYS = ("logic", "roll_compensation", "range_oracle")


def _check_saa_combination(where: str, overrides: dict[str, Any]) -> None:
    """Cross-field rules (e.g. r_th_rad >= r0_rad) are SAAParams' and SensorParams' own; build both to apply them."""
    from saa_core.params import SAAParams
    from study.world.sensor_params import SensorParams

    groups = split_overrides(overrides)
    saa = {k: v for k, v in groups["saa"].items() if k not in PIPELINE_KEYS}
    try:
        SAAParams().replace(**saa)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{where}: {exc}") from None
    try:
        SensorParams.from_mapping(groups["sensor"])
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{where}: [sensor] {exc}") from None


def _short(name: str) -> str:
    return name.split(".", 1)[1]


def _fmt(value: Any) -> str:
    return f"{value:.6g}" if isinstance(value, float) else str(value)


def _grid_arms(where: str, params: dict[str, Any]) -> list[tuple[str, dict[str, Any]]]:
    names = list(params)
    lists = []
    for name in names:
        values = params[name]
        name = ALIASES.get(name, name)
        if not isinstance(values, list) or not values:
            raise ValueError(f"{where} {name}: a grid sweep needs a non-empty list of values, got {values!r}")
        lists.append([check_override(f"{where} {name}", name, v) for v in values])
    arms = []
    names = [ALIASES.get(n, n) for n in names]
    for combo in itertools.product(*lists):
        overrides = dict(zip(names, combo, strict=True))
        arms.append((" ".join(f"{_short(k)}={_fmt(v)}" for k, v in overrides.items()), overrides))
    return arms


def _sample_arms(where: str, params: dict[str, Any], n_arms: int, seed: int) -> list[tuple[str, dict[str, Any]]]:
    laws = {}
    for name, spec in params.items():
        name = ALIASES.get(name, name)
        if name not in PARAMETERS:
            raise ValueError(f"{where}: unknown parameter {name!r}; allowed: {', '.join(PARAMETERS)}")
        try:
            laws[name] = parse_distribution(f"{where} {name}", spec)
        except DistributionError as exc:
            raise ValueError(str(exc)) from None
    rng = np.random.default_rng(np.random.SeedSequence(entropy=seed, spawn_key=(_SWEEP_SEED_KEY,)))
    arms = []
    for k in range(n_arms):
        overrides = {name: check_override(f"{where} {name} (draw {k})", name, law.sample(rng))
                     for name, law in laws.items()}
        label = " ".join(f"{_short(n)}={_fmt(v)}" for n, v in overrides.items())
        arms.append((f"sample{k:03d} {label}", overrides))
    return arms


def parse_arms(source: str, data: dict[str, Any], study_seed: int) -> list[dict[str, Any]]:
    """The arms of a parsed study TOML ``data``: unequipped first, then the equipped arms, ids 0, 1, 2, ..."""
    base: dict[str, Any] = {}
    for table in GROUPS:
        raw = data.get(table, {})
        if not isinstance(raw, dict):
            raise ValueError(f"{source}: [{table}] must be a table")
        base.update(_check_overrides(f"{source}: [{table}]", _flatten(table, raw)))

    named: list[tuple[str, dict[str, Any]]] = []
    unequipped: set[str] = set()  # explicit arms flown with the SAA off (an unequipped twin of a changed world)
    explicit = data.get("arm", [])
    if not isinstance(explicit, list):
        raise ValueError(f"{source}: [[arm]] must be an array of tables (write [[arm]], not [arm])")
    for k, arm in enumerate(explicit):
        where = f"{source}: [[arm]] #{k + 1}"
        unknown = sorted(set(arm) - {"name", "overrides", "saa_enabled"})
        if unknown:
            raise ValueError(f"{where}: unknown field(s) {unknown}; allowed ['name', 'overrides', 'saa_enabled']")
        name = arm.get("name")
        if not isinstance(name, str) or not name:
            raise ValueError(f"{where} name: every arm needs a non-empty name")
        enabled = arm.get("saa_enabled", True)
        if not isinstance(enabled, bool):
            raise ValueError(f"{where} saa_enabled: must be true or false, got {enabled!r}")
        if not enabled:
            unequipped.add(name)
        overrides = arm.get("overrides", {})
        if not isinstance(overrides, dict):
            raise ValueError(f"{where} overrides: must be a table of dotted names")
        named.append((name, _check_overrides(f"{where} overrides", _flatten("", overrides))))

    sweep = data.get("sweep")
    if sweep is not None:
        where = f"{source}: [sweep]"
        if not isinstance(sweep, dict):
            raise ValueError(f"{where} must be a table")
        unknown = sorted(set(sweep) - {"mode", "n_arms", "parameters"})
        if unknown:
            raise ValueError(f"{where}: unknown field(s) {unknown}; allowed ['mode', 'n_arms', 'parameters']")
        params = _flatten("", sweep.get("parameters", {}))
        if not params:
            raise ValueError(f"{where} parameters: name at least one parameter to sweep")
        mode = sweep.get("mode", "grid")
        if mode == "grid":
            if "n_arms" in sweep:
                raise ValueError(f"{where} n_arms: only for mode = \"sample\"")
            named += _grid_arms(f"{where} parameters", params)
        elif mode == "sample":
            n_arms = sweep.get("n_arms")
            if isinstance(n_arms, bool) or not isinstance(n_arms, int) or not 1 <= n_arms <= 10_000:
                raise ValueError(f"{where} n_arms: mode = \"sample\" needs an integer 1 .. 10000, got {n_arms!r}")
            named += _sample_arms(f"{where} parameters", params, n_arms, study_seed)
        else:
            raise ValueError(f"{where} mode = {mode!r}; allowed \"grid\", \"sample\"")

    if not named:
        named = [("equipped", {})]
    # The unequipped reference flies in the study's world: its base intruder, atmosphere and autopilot settings
    # (the SAA and sensor ones do not apply with the SAA off), so every risk ratio compares like with like.
    world = {k: v for k, v in base.items() if k.split(".", 1)[0] in WORLD_GROUPS}
    arms = [{"arm_id": 0, "name": UNEQUIPPED, "saa_enabled": False, "overrides": world}]
    seen = {UNEQUIPPED}
    for name, overrides in named:
        if name in seen:
            raise ValueError(f"{source}: arm name {name!r} is used twice")
        seen.add(name)
        _check_saa_combination(f"{source}: arm {name!r}", {**base, **overrides})
        arms.append({"arm_id": len(arms), "name": name, "saa_enabled": name not in unequipped,
                     "overrides": {**base, **overrides}})
    return arms


def split_overrides(overrides: dict[str, Any]) -> dict[str, dict[str, Any]]:
    """``{"saa.r0_rad": 0.1, "autopilot.turn_mode": "bank"}`` -> ``{"saa": {"r0_rad": 0.1}, "autopilot": {...}}``;
    every group of ``GROUPS`` is present (empty when not overridden)."""
    out: dict[str, dict[str, Any]] = {group: {} for group in GROUPS}
    for name, value in overrides.items():
        group, key = name.split(".", 1)
        out[group][key] = value
    return out
