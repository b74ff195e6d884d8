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

import numpy

from study.world.sensing.sensor_profile import profile_path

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
    """One line, e.g. ``saa-envelope 0.1.0 src 1a2b3c4d5e6f jsbsim 1.2.1 numpy 2.1.3``. JSBSim's version is that of
    its installed distribution (the same string as ``jsbsim.__version__``; a test holds them equal), so that reading
    a store's identity loads no flight library (the ``reports-fly-nothing`` contract of pyproject.toml)."""
    jsbsim = metadata.version("jsbsim")
    return f"saa-envelope {package_version()} src {source_hash()} jsbsim {jsbsim} numpy {numpy.__version__}"


def file_digest(path: str | Path) -> str:
    """SHA-256 (first 16 hex digits) of a file's bytes; ``missing`` if it cannot be read."""
    try:
        return hashlib.sha256(Path(path).read_bytes()).hexdigest()[:16]
    except OSError:
        return "missing"


def scenario_inputs(scenario) -> list[Path]:
    """The files one scenario reads: its file and its sensor profile (for a command's output checks)."""
    profile = scenario.sensor.profile
    return [Path(scenario.source), *([profile_path(profile)] if profile else [])]


def input_digests(files: dict[str, Path]) -> dict[str, tuple[str, str]]:
    """``label -> (path, sha256)`` of every file of a study's ``inputs()`` (``study.mc.inputs``): ``--resume``
    compares the digests."""
    return {label: (str(path), file_digest(path)) for label, path in files.items()}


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
