"""Re-flying stored runs of a study from their seeds, checked against what is stored, and their time series.

A stored run holds its encounter record, its arm and its flight seed (``study.mc.store.refly_spec``); flying that
again through ``study.mc.flight.encounter_scenario`` and ``study.encounter.engine.run_encounter`` (what the runner's
flight
function does) gives the full ``EncounterResult`` with its log, which the store does not keep. Everything is
seeded, so the re-flown metrics must equal the stored ones bit for bit; ``result.extra["metric_differences"]``
lists any that do not (empty when they all match).

``result.extra`` also names the run for the report pages: ``arm``, ``arm_id``, ``encounter_index``, ``run_id``,
``seed``.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from study.encounter import metrics
from study.encounter.exports.geodetic import geodetic_columns
from study.encounter.log import series_fields
from study.mc import store
from study.mc.flight import run


def fly_spec(spec: dict[str, Any]):
    """Fly a ``store.refly_spec`` again; the ``EncounterResult`` with ``extra`` filled in (see the module doc)."""
    seed = int(spec["seed"])
    result = run(spec["record"], spec["arm"], seed)
    stored = spec.get("metrics") or {}
    differences = metric_differences(stored, result.metrics) if spec.get("status", "ok") == "ok" else {}
    result.extra.update(
        {
            "arm": spec["arm"]["name"],
            "arm_id": int(spec["arm"]["arm_id"]),
            "encounter_index": int(spec["record"]["encounter_index"]),
            "run_id": int(spec["run_id"]),
            "seed": seed,
            "stored_status": spec.get("status", "ok"),
            "stored_metrics": stored,
            "metric_differences": differences,
        }
    )
    return result


def refly(path: str | Path, run_id: int):
    """The stored run ``run_id`` of the results file ``path``, flown again from its seed."""
    return fly_spec(store.refly_spec(path, run_id))


def refly_worst(
    path: str | Path, n: int = 3, arm: str | None = None, baseline: bool = True, progress=None
) -> list[tuple]:
    """The ``n`` equipped runs with the smallest minimum separation (of one arm if named), worst first, each
    flown again as ``(result, unequipped_result_or_None)``: the unequipped run of the same encounter, if stored
    and ``baseline``, is flown too for comparison. ``progress`` wraps the list of runs (e.g. ``tqdm``)."""
    pairs = []
    specs = store.worst_runs(path, n, arm=arm, saa_enabled=True)
    for spec in progress(specs) if progress is not None else specs:
        result = fly_spec(spec)
        twin = store.run_id_of(path, spec["encounter_index"], 0) if baseline else None
        pairs.append((result, refly(path, twin) if twin is not None else None))
    return pairs


def _plain(x: Any) -> Any:
    if hasattr(x, "item"):  # numpy scalars
        return x.item()
    if hasattr(x, "value") and not isinstance(x, int | float | str):  # enums, stored as their value
        return x.value
    return x


def _same(a: Any, b: Any) -> bool:
    """Exactly equal, type included (JSON keeps int, float and bool apart); NaN equals NaN."""
    a, b = _plain(a), _plain(b)
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True
    return type(a) is type(b) and a == b


def metric_differences(stored: dict[str, Any], flown: dict[str, Any]) -> dict[str, tuple[Any, Any]]:
    """``{name: (stored, flown)}`` for every stored metric that the re-flight does not reproduce exactly (NaN
    equals NaN; one the re-flight lacks counts as different). Metrics added to the engine after the study was
    flown are not compared: the store cannot disagree with them."""
    out = {}
    for key in sorted(stored):
        a, b = stored.get(key, "<missing>"), flown.get(key, "<missing>")
        if not _same(a, b):
            out[key] = (a, b)
    return out


def mismatch_warning(result) -> str | None:
    """A one-line warning naming the run if its re-flown metrics differ from the stored ones, else None."""
    diff = result.extra.get("metric_differences") or {}
    if not diff:
        return None
    items = ", ".join(f"{k}: stored {a!r}, re-flown {b!r}" for k, (a, b) in list(diff.items())[:4])
    more = f" (+{len(diff) - 4} more)" if len(diff) > 4 else ""
    return (
        f"warning: run {result.extra.get('run_id')} (encounter {result.extra.get('encounter_index')}, arm "
        f"{result.extra.get('arm')!r}) re-flown from seed {result.extra.get('seed')} does not reproduce its "
        f"stored metrics: {items}{more}"
    )


# -- time series -------------------------------------------------------------------------------------------------
def timeseries(result) -> pd.DataFrame:
    """One row per logged frame of an ``EncounterResult``: time, both aircraft's positions (local NED, and
    latitude / longitude / altitude MSL: ``study.encounter.exports.geodetic``) and attitudes, the
    host's rates, air data and surfaces, the true bearing, detections, SAA mode, commands and envelope; plus
    ``separation_m`` (3-D, at the frame) and ``path_deviation_m``. The run's ids (``extra``) lead each row."""
    log = result.log
    cols: dict[str, Any] = {}
    for key in ("run_id", "encounter_index", "arm"):
        if key in result.extra:
            cols[key] = result.extra[key]
    scalars, vectors, texts = series_fields()  # the columns, from EncounterLog's field metadata
    cols["t_s"] = np.asarray(log.t_s, dtype=float)
    n = cols["t_s"].shape[0]
    for name in scalars[1:]:
        cols[name] = np.asarray(getattr(log, name))
    for name, labels in vectors.items():
        values = np.asarray(getattr(log, name), dtype=float).reshape(n, len(labels))
        for j, label in enumerate(labels):
            cols[label] = values[:, j]
    for name in texts:
        cols[name] = list(getattr(log, name))
    for name, values in sorted(log.surfaces.items()):
        cols[f"surface_{name}"] = np.asarray(values, dtype=float)
    cols.update(geodetic_columns(result))  # latitude, longitude, altitude MSL of both aircraft
    rel = np.asarray(log.intruder_position_ned_m, dtype=float) - np.asarray(log.host_position_ned_m, dtype=float)
    cols["separation_m"] = np.linalg.norm(rel, axis=1)
    cols["path_deviation_m"] = metrics.planned_path_deviation_m(log)  # the stored metric's, wind included
    return pd.DataFrame(cols)
