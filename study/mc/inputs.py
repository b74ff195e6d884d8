"""The files a parsed study reads besides the study file (base scenario, encounter table, MIT LL model file, sensor
profiles), by label: each study kind's ``inputs()``, whose bytes the store records (``study.identity.input_digests``)
so that ``--resume`` refuses a changed input. Apart from the store so that reading a store loads no scenario."""

from __future__ import annotations

from pathlib import Path

from study.airspace.uncor import model_path
from study.encounter.scenario import load_scenario
from study.world.sensing.sensor_profile import profile_path


def study_inputs(study) -> dict[str, Path]:
    """Every file a parsed study reads besides the study file, by a label that does not depend on the working
    folder: the base scenario, the encounter table, the MIT LL model file and each sensor profile. Works on the
    three study types (``study.mc.studyfile.Study``, ``study.mc.encounter_study.EncounterStudy`` and the serial
    runner's ``study.mc.encounter_set.EncounterStudy``)."""
    files: dict[str, Path] = {}
    base = getattr(study, "base", None)
    scenario = getattr(study, "data", {}).get("host", {}).get("scenario") if base is None else None
    if scenario is not None or getattr(study, "encounter_source", None):
        base = load_scenario(scenario or "paper-1-head-on")
    profiles = set()
    if base is not None:
        files["base scenario"] = Path(base.source)
        profiles.add(base.sensor.profile)
    source = getattr(study, "encounter_source", getattr(study, "source", None))
    if source == "mitll-uncor":
        files["encounter model file"] = model_path(study.model)
    if getattr(study, "table", None):
        files["encounter table"] = Path(study.table)
    for arm in getattr(study, "arms", ()):
        overrides = arm["overrides"] if isinstance(arm, dict) else dict(arm.overrides)
        profiles |= {v for k, v in overrides.items() if k.rsplit(".", 1)[-1] == "profile"}
    profiles |= {getattr(study, "data", {}).get("sensor", {}).get("profile")}
    for name in sorted(p for p in profiles if isinstance(p, str) and p):
        files[f"sensor profile {name!r}"] = profile_path(name)
    return files
