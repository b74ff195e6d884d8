"""One flown (encounter, arm) of a study: what a task returns and the store writes as one row of ``runs``."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any


@dataclass(frozen=True)
class RunRecord:
    """A finished run (``study.mc.runner.fly_one``), failed or not; ``study.mc.store.ResultStore.write_runs``
    stores it."""

    encounter_index: int
    arm_id: int
    seed: int  # the encounter's flight seed (the same for every arm: paired comparison)
    record: dict[str, Any]  # the encounter as flown (``StudySource.record``)
    status: str  # "ok" or "failed"
    error: str  # why it failed ("" when ok)
    metrics: dict[str, Any]  # the flight function's metrics ({} when failed)
    wall_time_s: float | None  # None: the task died before it could time the run
    worker: str | None  # host:pid of the worker that flew it
    software_version: str
    code_identity: str  # ``study.identity.code_identity`` of the code that flew it

    @property
    def ok(self) -> bool:
        return self.status == "ok"
