"""Study arms: named sets of dotted parameter overrides, flown on the same encounters and seeds (paired).

Arm 0 is always ``unequipped`` (SAA off). The equipped arms come from, in this order:

    [saa] / [sensor] / [autopilot] / [intruder] / [atmosphere]   base overrides, applied to every equipped arm
    [[arm]]                          explicit arms:  name = "paper", overrides = {"saa.r0_rad" = 0.1}
    [sweep]                          mode = "grid":   cartesian product of the lists in [sweep.parameters]
                                     mode = "sample": n_arms draws of the distributions in [sweep.parameters]

With none of ``[[arm]]`` and ``[sweep]`` there is one equipped arm, ``equipped``, with the base overrides.
An arm is a plain dict ``{"arm_id", "name", "saa_enabled", "overrides"}`` (JSON-serialisable), plus ``"dimension"``
and ``"value"`` when the [[arm]] gives them (a stress study, ``study.mc.stress``).
"""

from __future__ import annotations

import enum
import itertools
from typing import Any

import numpy as np

from saa_core.params import SAAParams
from study.encounter import schema
from study.encounter.logics import PluginLogic, logic_options, resolve_logic
from study.mc.distributions import DistributionError, parse_distribution
from study.world.sensing.sensor_params import SensorParams

UNEQUIPPED = "unequipped"
# The fields of an explicit [[arm]]; dimension and value place it in a stress study (study.mc.stress).
ARM_FIELDS = ("name", "overrides", "saa_enabled", "dimension", "value")
_SWEEP_SEED_KEY = 2**40  # spawn key of the sweep's random stream; encounter keys are the indices (< 1e7)


# Every parameter a study may override is an option of the scenario schema (``study.encounter.schema``):
# ``group.field``, units in the names, its check and its allowed values from there.
GROUPS = tuple(schema.OPTION_GROUPS)
WORLD_GROUPS = ("autopilot", "intruder", "atmosphere")  # what changes the flight, not the equipment
# Study only: start the manoeuvre this long before the encounter's sampled closest approach (so that the intruder
# manoeuvres during the avoidance, and the conflict is not simply removed long before it).
STUDY_ONLY = {"intruder.maneuver_before_cpa_s": schema.Number(0.0, 3600.0)}
PARAMETERS = (*schema.option_names(), *STUDY_ONLY)
# [saa] keys that choose the onboard pipeline rather than tune it (not SAAParams fields).
PIPELINE_KEYS = tuple(schema.PIPELINE)

# Short names accepted in study files for the SAAParams fields (the paper's symbols).
ALIASES = {
    "saa.lambda1": "saa.lambda1_1_s",
    "saa.lambda2": "saa.lambda2_1_s",
    "sensor.max_range_m": "sensor.max_detection_range_m",
}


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
    """Validate one override against the scenario schema; raises ValueError naming ``where`` (file and field) and
    what is allowed. Returns the value as the scenario builder takes it (numbers as float, choices as strings)."""
    name = ALIASES.get(name, name)
    if name in STUDY_ONLY:
        return STUDY_ONLY[name].parse(where, name, value)
    checked = schema.check_option(where, name, value)
    return checked.value if isinstance(checked, enum.Enum | PluginLogic) else checked


def _check_overrides(where: str, overrides: dict[str, Any]) -> dict[str, Any]:
    return {ALIASES.get(name, name): check_override(f"{where} {name}", name, v) for name, v in overrides.items()}


def _check_saa_combination(where: str, overrides: dict[str, Any]) -> None:
    """Cross-field rules (e.g. r_th_rad >= r0_rad) are SAAParams' and SensorParams' own; build both to apply them."""
    groups = split_overrides(overrides)
    # A plug-in logic's parameters are checked by its own declared schema, before any flight.
    logic = resolve_logic(f"{where}: saa.logic", groups["saa"].get("logic", "envelope"))
    logic_options(where, logic, groups["logic"])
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
            check_override(f"{where} {name}", name, None)  # raises: unknown, or not a study parameter
        try:
            laws[name] = parse_distribution(f"{where} {name}", spec)
        except DistributionError as exc:
            raise ValueError(str(exc)) from None
    rng = np.random.default_rng(np.random.SeedSequence(entropy=seed, spawn_key=(_SWEEP_SEED_KEY,)))
    arms = []
    for k in range(n_arms):
        overrides = {
            name: check_override(f"{where} {name} (draw {k})", name, law.sample(rng)) for name, law in laws.items()
        }
        label = " ".join(f"{_short(n)}={_fmt(v)}" for n, v in overrides.items())
        arms.append((f"sample{k:03d} {label}", overrides))
    return arms


def parse_arms(source: str, data: dict[str, Any], study_seed: int) -> list[dict[str, Any]]:
    """The arms of a parsed study TOML ``data``: unequipped first, then the equipped arms, ids 0, 1, 2, ..."""
    base = _base_overrides(source, data)
    named = _explicit_arms(source, data.get("arm", [])) + _sweep_arms(source, data.get("sweep"), study_seed)
    if not named:
        named = [("equipped", {}, {})]
    # The unequipped reference flies in the study's world: its base intruder, atmosphere and autopilot settings
    # (the SAA and sensor ones do not apply with the SAA off), so every risk ratio compares like with like.
    world = {k: v for k, v in base.items() if k.split(".", 1)[0] in WORLD_GROUPS}
    arms = [{"arm_id": 0, "name": UNEQUIPPED, "saa_enabled": False, "overrides": world}]
    seen = {UNEQUIPPED}
    for name, overrides, extra in named:
        if name in seen:
            raise ValueError(f"{source}: arm name {name!r} is used twice")
        seen.add(name)
        _check_saa_combination(f"{source}: arm {name!r}", {**base, **overrides})
        arms.append(
            {
                "arm_id": len(arms),
                "name": name,
                "saa_enabled": extra.get("saa_enabled", True),
                "overrides": {**base, **overrides},
                **extra.get("axis", {}),
            }
        )
    return arms


def _base_overrides(source: str, data: dict[str, Any]) -> dict[str, Any]:
    """[saa] / [sensor] / [autopilot] / [intruder] / [atmosphere]: the overrides of every equipped arm."""
    base: dict[str, Any] = {}
    for table in GROUPS:
        raw = data.get(table, {})
        if not isinstance(raw, dict):
            raise ValueError(f"{source}: [{table}] must be a table")
        base.update(_check_overrides(f"{source}: [{table}]", _flatten(table, raw)))
    return base


def _explicit_arms(source: str, explicit: Any) -> list[tuple[str, dict[str, Any], dict[str, Any]]]:
    """The [[arm]] tables as ``(name, overrides, extra)``; ``extra``: ``saa_enabled`` (false: an unequipped twin
    of a changed world) and the arm's stress ``axis``, if given."""
    if not isinstance(explicit, list):
        raise ValueError(f"{source}: [[arm]] must be an array of tables (write [[arm]], not [arm])")
    out = []
    for k, arm in enumerate(explicit):
        where = f"{source}: [[arm]] #{k + 1}"
        if not isinstance(arm, dict):
            raise ValueError(f"{where} must be a table ({', '.join(ARM_FIELDS)}), got {arm!r}")
        unknown = sorted(set(arm) - set(ARM_FIELDS))
        if unknown:
            raise ValueError(f"{where}: unknown field(s) {unknown}; allowed {list(ARM_FIELDS)}")
        name = arm.get("name")
        if not isinstance(name, str) or not name:
            raise ValueError(f"{where} name: every arm needs a non-empty name")
        enabled = arm.get("saa_enabled", True)
        if not isinstance(enabled, bool):
            raise ValueError(f"{where} saa_enabled: must be true or false, got {enabled!r}")
        overrides = arm.get("overrides", {})
        if not isinstance(overrides, dict):
            raise ValueError(f"{where} overrides: must be a table of dotted names")
        checked = _check_overrides(f"{where} overrides", _flatten("", overrides))
        out.append((name, checked, {"saa_enabled": enabled, "axis": _axis(where, arm)}))
    return out


def _sweep_arms(source: str, sweep: Any, study_seed: int) -> list[tuple[str, dict[str, Any], dict[str, Any]]]:
    """The arms of [sweep] (grid or sampled) as ``(name, overrides, {})``."""
    if sweep is None:
        return []
    where = f"{source}: [sweep]"
    if not isinstance(sweep, dict):
        raise ValueError(f"{where} must be a table")
    unknown = sorted(set(sweep) - {"mode", "n_arms", "parameters"})
    if unknown:
        raise ValueError(f"{where}: unknown field(s) {unknown}; allowed ['mode', 'n_arms', 'parameters']")
    if not isinstance(sweep.get("parameters", {}), dict):
        raise ValueError(f"{where} parameters: must be a table of dotted names, got {sweep['parameters']!r}")
    params = _flatten("", sweep.get("parameters", {}))
    if not params:
        raise ValueError(f"{where} parameters: name at least one parameter to sweep")
    mode = sweep.get("mode", "grid")
    if mode == "grid":
        if "n_arms" in sweep:
            raise ValueError(f'{where} n_arms: only for mode = "sample"')
        arms = _grid_arms(f"{where} parameters", params)
    elif mode == "sample":
        n_arms = sweep.get("n_arms")
        if isinstance(n_arms, bool) or not isinstance(n_arms, int) or not 1 <= n_arms <= 10_000:
            raise ValueError(f'{where} n_arms: mode = "sample" needs an integer 1 .. 10000, got {n_arms!r}')
        arms = _sample_arms(f"{where} parameters", params, n_arms, study_seed)
    else:
        raise ValueError(f'{where} mode = {mode!r}; allowed "grid", "sample"')
    return [(name, overrides, {}) for name, overrides in arms]


def _axis(where: str, arm: dict[str, Any]) -> dict[str, Any]:
    """An explicit arm's place in a stress study: ``dimension`` (what it stresses) and ``value`` (a number on that
    dimension's axis, or a word for a kind); both or neither."""
    if ("dimension" in arm) != ("value" in arm):
        raise ValueError(f"{where}: give both dimension and value, or neither")
    if "dimension" not in arm:
        return {}
    dimension, value = arm["dimension"], arm["value"]
    if not isinstance(dimension, str) or not dimension:
        raise ValueError(f"{where} dimension: must be a non-empty string, got {dimension!r}")
    if isinstance(value, bool) or not isinstance(value, int | float | str) or value == "":
        raise ValueError(f"{where} value: must be a number or a non-empty string, got {value!r}")
    return {"dimension": dimension, "value": float(value) if isinstance(value, int | float) else value}


def split_overrides(overrides: dict[str, Any]) -> dict[str, dict[str, Any]]:
    """``{"saa.r0_rad": 0.1, "autopilot.turn_mode": "bank"}`` -> ``{"saa": {"r0_rad": 0.1}, "autopilot": {...}}``;
    every group of ``GROUPS`` is present (empty when not overridden)."""
    out: dict[str, dict[str, Any]] = {group: {} for group in GROUPS}
    for name, value in overrides.items():
        group, key = name.split(".", 1)
        out[group][key] = value
    return out
