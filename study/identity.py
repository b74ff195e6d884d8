"""The identity of the code that produced a result: package version, a hash of the source tree, JSBSim and numpy.

Stored with every run (``study.mc.store``) so that a store never silently mixes results of two codes: the source
hash covers every file that can change a flown number (``saa_core/``, ``study/`` and the ``aircraft/`` models), so
an uncommitted edit counts as other code, which a git commit id would miss.
"""

from __future__ import annotations

import functools
import hashlib
from importlib import metadata
from pathlib import Path

import numpy

ROOT = Path(__file__).resolve().parents[1]
_HASHED = (("saa_core", "*.py"), ("study", "*.py"), ("study", "*.toml"), ("aircraft", "*.xml"), ("aircraft", "*.toml"))


@functools.cache  # importlib.metadata reads the installed metadata: ~2 ms a call, and it is asked once per task
def package_version() -> str:
    try:
        return metadata.version("saa-envelope")
    except metadata.PackageNotFoundError:
        return "unknown"


@functools.cache
def source_hash() -> str:
    """SHA-256 (first 12 hex digits) over the relative path and bytes of every hashed source file, sorted."""
    digest = hashlib.sha256()
    files = sorted(
        {p for folder, pattern in _HASHED for p in (ROOT / folder).rglob(pattern) if "__pycache__" not in p.parts}
    )
    for path in files:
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
