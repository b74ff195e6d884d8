"""The identity of what produced a result: the code (package version, a hash of the source tree, JSBSim and
numpy) and the bytes of every file a study reads.

The code identity is stored with every run (``study.mc.store``) so that a store never silently mixes results of
two codes: the source hash covers every file that can change a flown number (``saa_core/``, ``study/`` with its
scenarios, studies, sensor profiles and packaged MIT LL model files, and the ``aircraft/`` models), so an
uncommitted edit counts as other code, which a git commit id would miss. ``input_digests`` adds what a study reads
from anywhere (an external base scenario, encounter table, model file, the sensor profiles): the store records
it and refuses a ``--resume`` after any of them changed. The study file itself is compared by its parsed content
(``canonical_json``: comments do not count).
"""

from __future__ import annotations

import functools
import hashlib
from importlib import metadata
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
_HASHED = (
    ("saa_core", "*.py"),
    ("study", "*.py"),
    ("study", "*.toml"),
    ("study", "*.txt"),  # the packaged MIT LL model files
    ("aircraft", "*.xml"),
    ("aircraft", "*.toml"),
)


@functools.cache  # importlib.metadata reads the installed metadata: ~2 ms a call, and it is asked once per task
def package_version() -> str:
    try:
        return metadata.version("saa-envelope")
    except metadata.PackageNotFoundError:
        return "unknown"


def hashed_files() -> list[Path]:
    """Every file the source hash covers, sorted."""
    return sorted(
        {p for folder, pattern in _HASHED for p in (ROOT / folder).rglob(pattern) if "__pycache__" not in p.parts}
    )


@functools.cache
def source_hash() -> str:
    """SHA-256 (first 12 hex digits) over the relative path and bytes of every hashed source file, sorted."""
    digest = hashlib.sha256()
    for path in hashed_files():
        digest.update(path.relative_to(ROOT).as_posix().encode() + b"\0")
        digest.update(path.read_bytes() + b"\0")
    return digest.hexdigest()[:12]


@functools.cache
def code_identity() -> str:
    """One line, e.g. ``saa-envelope 0.1.0 src 1a2b3c4d5e6f jsbsim 1.2.1 numpy 2.1.3``."""
    import jsbsim
    import numpy

    return f"saa-envelope {package_version()} src {source_hash()} jsbsim {jsbsim.__version__} numpy {numpy.__version__}"


def file_digest(path: str | Path) -> str:
    """SHA-256 (first 16 hex digits) of a file's bytes; ``missing`` if it cannot be read."""
    try:
        return hashlib.sha256(Path(path).read_bytes()).hexdigest()[:16]
    except OSError:
        return "missing"


def study_inputs(study) -> dict[str, Path]:
    """Every file a parsed study reads besides the study file, by a label that does not depend on the working
    folder: the base scenario, the encounter table, the MIT LL model file and each sensor profile. Works on the
    three study types (``study.mc.studyfile.Study``, ``study.mc.encounter_study.EncounterStudy`` and the serial
    runner's ``study.mc.encounter_set.EncounterStudy``)."""
    from study.world.sensing.sensor_profile import profile_path

    files: dict[str, Path] = {}
    base = getattr(study, "base", None)
    scenario = getattr(study, "data", {}).get("host", {}).get("scenario") if base is None else None
    if scenario is not None or getattr(study, "encounter_source", None):
        from study.encounter.scenario import load_scenario

        base = load_scenario(scenario or "paper-1-head-on")
    profiles = set()
    if base is not None:
        files["base scenario"] = Path(base.source)
        profiles.add(base.sensor.profile)
    source = getattr(study, "encounter_source", getattr(study, "source", None))
    if source == "mitll-uncor":
        from study.airspace.uncor import model_path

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


def scenario_inputs(scenario) -> list[Path]:
    """The files one scenario reads: its file and its sensor profile (for a command's output checks)."""
    from study.world.sensing.sensor_profile import profile_path

    profile = scenario.sensor.profile
    return [Path(scenario.source), *([profile_path(profile)] if profile else [])]


def input_digests(study) -> dict[str, tuple[str, str]]:
    """``label -> (path, sha256)`` of every file of ``study_inputs``: ``--resume`` compares the digests."""
    return {label: (str(path), file_digest(path)) for label, path in study_inputs(study).items()}


def changed_inputs(stored: dict[str, tuple[str, str]], now: dict[str, tuple[str, str]]) -> list[str]:
    """What differs between two ``input_digests``, one phrase per input (empty: the same bytes everywhere)."""
    out = []
    for label in sorted(set(stored) | set(now)):
        old, new = stored.get(label), now.get(label)
        if old is None:
            out.append(f"{label} {new[0]} was not read before")
        elif new is None:
            out.append(f"{label} {old[0]} is no longer read")
        elif old[1] != new[1]:
            out.append(f"{label} {new[0]} changed (sha256 {old[1]} -> {new[1]})")
    return out
