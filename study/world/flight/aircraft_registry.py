"""The aircraft a study may fly, by name: the project's own models (folders of ``aircraft/``) and the JSBSim
shipped models the project supports (their trim envelopes are measured, ``study.world.flight.trim_envelope``).

A name is looked up here and nowhere reaches JSBSim unchecked: no paths, no ``..``, no other model, so a scenario
cannot make JSBSim read (and obey the ``<output>`` directives of) an XML file of its choosing.
"""

from __future__ import annotations

from pathlib import Path

from study.errors import SAAStudyError

PROJECT_AIRCRAFT_DIR = Path(__file__).resolve().parents[3] / "aircraft"
# folders of aircraft/: host_uav with the source of every number (aircraft/README.md); c172p a copy of JSBSim's
# bundled model without its ground contacts (study.world.flight.model_copies)
PROJECT_MODELS = ("host_uav", "c172p")
JSBSIM_MODELS = ("J3Cub", "c182", "t6texan2")  # from JSBSim's package as it ships: the other GA intruders
SUPPORTED_AIRCRAFT = PROJECT_MODELS + JSBSIM_MODELS


class UnknownAircraft(SAAStudyError, ValueError):
    """An aircraft name outside the registry."""


def check_aircraft(name: object, where: str = "aircraft") -> str:
    """``name`` if it is a supported aircraft; ``UnknownAircraft`` (one line naming the choices) otherwise."""
    if not isinstance(name, str) or name not in SUPPORTED_AIRCRAFT:
        raise UnknownAircraft(
            f"{where} = {name!r} is not a supported aircraft; choose one of {', '.join(SUPPORTED_AIRCRAFT)}"
        )
    return name


def model_xml(name: str) -> Path:
    """The top-level XML file of a supported model."""
    import jsbsim  # lazy: checking a name needs no JSBSim (~35 ms of import; test_trust_inputs.py)

    check_aircraft(name)
    if name in PROJECT_MODELS:
        return PROJECT_AIRCRAFT_DIR / name / f"{name}.xml"
    return Path(jsbsim.get_default_root_dir()) / "aircraft" / name / f"{name}.xml"
