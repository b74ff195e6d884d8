"""What the runner and the store need of a study, whichever kind it is: the study-source protocol.

Two kinds implement it: a sampled study (``study.mc.studyfile.Study``, encounters drawn from its laws by
``study.mc.sampling``) and an encounter-set study (``study.mc.encounter_study.EncounterStudy``, an MIT LL model or a
table). The runner asks a study for encounter ``i`` (``record``) and for the form a task carries (``for_tasks``);
the store keeps ``text`` and ``canonical_json()``. Both kinds raise ``StudyError`` for a file that cannot be run.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Protocol, runtime_checkable


class StudyError(ValueError):
    """A study file that cannot be run; the message names the file and the field."""


@runtime_checkable
class StudySource(Protocol):
    """A parsed study as the runner and the store read it; picklable (shipped to Dask workers)."""

    source: str  # file path as given (for messages)
    text: str  # the TOML text as read
    data: dict[str, Any]  # the parsed TOML
    name: str
    seed: int
    n_encounters: int
    arms: list[dict[str, Any]]

    def canonical_json(self) -> str:
        """What must match for ``--resume``: the parsed content except the encounter count."""
        ...

    def record(self, index: int) -> dict[str, Any]:
        """Encounter ``index`` as a JSON-serialisable record (the form ``study.mc.flight.fly`` flies)."""
        ...

    @property
    def ships_records(self) -> bool:
        """True when the records travel with the tasks (an encounter table a remote worker may not see)."""
        ...

    def for_tasks(self) -> StudySource:
        """The study as a task carries it."""
        ...

    def inputs(self) -> dict[str, Path]:
        """The files the study reads besides its own (base scenario, table, model file, sensor profiles), by label:
        their bytes are the study's identity on ``--resume``."""
        ...


def read_study_text(path: str | Path) -> str:
    """A study file's text, or a one-line StudyError naming the file."""
    try:
        return Path(path).read_text(encoding="utf-8")
    except OSError as exc:
        raise StudyError(f"{path}: cannot read the study file: {exc}") from None
