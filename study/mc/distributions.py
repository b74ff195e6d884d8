"""Sampling laws as written in a study file: a constant, or ``{dist = "uniform" | "normal" | "choice", ...}``.

    miss_horizontal_m = 0.0                                      # constant
    miss_horizontal_m = {dist = "uniform", low = -150.0, high = 150.0}
    miss_vertical_m = {dist = "normal", mean = 0.0, std = 15.0}  # optional low/high truncate (by redrawing)
    intruder_aircraft = {dist = "choice", values = ["host_uav", "c172p"], weights = [0.7, 0.3]}
    r0_rad = {dist = "loguniform", low = 0.02, high = 0.2}

Every draw takes the caller's ``numpy.random.Generator``; nothing here holds random state.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from study.checks import is_finite_real, is_real

_MAX_REDRAWS = 1000


class DistributionError(ValueError):
    """A distribution spec that cannot be sampled; the message names the study file and the field."""


@dataclass(frozen=True)
class Distribution:
    kind: str  # "constant", "uniform", "loguniform", "normal", "choice"
    params: dict[str, Any]

    def sample(self, rng: np.random.Generator) -> Any:
        p = self.params
        if self.kind == "constant":
            return p["value"]
        if self.kind == "uniform":
            return float(rng.uniform(p["low"], p["high"]))
        if self.kind == "loguniform":
            return float(math.exp(rng.uniform(math.log(p["low"]), math.log(p["high"]))))
        if self.kind == "normal":
            for _ in range(_MAX_REDRAWS):
                x = float(rng.normal(p["mean"], p["std"]))
                if p["low"] <= x <= p["high"]:
                    return x
            raise DistributionError(
                f"normal({p['mean']}, {p['std']}) truncated to [{p['low']}, {p['high']}] "
                f"gave no value in {_MAX_REDRAWS} draws"
            )
        if self.kind == "choice":
            k = int(rng.choice(len(p["values"]), p=p["weights"]))
            return p["values"][k]
        raise AssertionError(self.kind)

    def support(self) -> list[Any] | None:
        """The finite set of values for ``choice`` and ``constant``, None for continuous laws."""
        if self.kind == "constant":
            return [self.params["value"]]
        if self.kind == "choice":
            return list(self.params["values"])
        return None

    def bounds(self) -> tuple[float, float]:
        """Smallest and largest value the law produces; for a normal, its truncation or mean -+ 8 std."""
        p = self.params
        if self.kind in ("uniform", "loguniform"):
            return float(p["low"]), float(p["high"])
        if self.kind == "normal":
            return max(p["low"], p["mean"] - 8 * p["std"]), min(p["high"], p["mean"] + 8 * p["std"])
        values = self.support() or []
        nums = [v for v in values if is_real(v)]
        if len(nums) != len(values):
            raise DistributionError("bounds of a non-numeric law")
        return float(min(nums)), float(max(nums))


def _number(where: str, key: str, value: Any) -> float:
    if not is_finite_real(value):
        raise DistributionError(f"{where}.{key} must be a finite number, got {value!r}")
    return float(value)


# The keys each kind of distribution table takes (besides "dist").
DIST_KEYS = {
    "constant": {"value"},
    "uniform": {"low", "high"},
    "loguniform": {"low", "high"},
    "normal": {"mean", "std", "low", "high"},
    "choice": {"values", "weights"},
}


def parse_distribution(where: str, spec: Any) -> Distribution:
    """Parse one field of a study file; ``where`` is ``"file.toml: table.field"`` for the error messages."""
    if isinstance(spec, dict):
        return _table_distribution(where, spec)
    if isinstance(spec, list):
        raise DistributionError(f'{where}: a list is not a distribution; write {{dist = "choice", values = [...]}}')
    if is_real(spec) and not math.isfinite(float(spec)):
        raise DistributionError(f"{where}: must be finite, got {spec!r}")
    return Distribution("constant", {"value": spec})


def _table_distribution(where: str, spec: dict[str, Any]) -> Distribution:
    """A field written as a table: ``{dist = "uniform", low = ..., high = ...}`` and the like."""
    if "dist" not in spec:
        raise DistributionError(
            f"{where}: a table here needs a 'dist' key (uniform, normal, choice, ...), got keys {sorted(spec)}"
        )
    kind = spec["dist"]
    if not isinstance(kind, str):
        raise DistributionError(f"{where}: dist must be a name (uniform, normal, choice, ...), got {kind!r}")
    if kind not in DIST_KEYS:
        raise DistributionError(f"{where}: unknown dist {kind!r}; allowed {sorted(DIST_KEYS)}")
    extra = set(spec) - DIST_KEYS[kind] - {"dist"}
    if extra:
        raise DistributionError(
            f"{where}: unknown keys {sorted(extra)} for dist {kind!r}; allowed {sorted(DIST_KEYS[kind])}"
        )
    if kind == "constant":
        if "value" not in spec:
            raise DistributionError(f"{where}: dist 'constant' needs 'value'")
        return Distribution("constant", {"value": spec["value"]})
    if kind in ("uniform", "loguniform"):
        return _uniform(where, kind, spec)
    if kind == "normal":
        return _normal(where, spec)
    return _choice(where, spec)


def _uniform(where: str, kind: str, spec: dict[str, Any]) -> Distribution:
    for key in ("low", "high"):
        if key not in spec:
            raise DistributionError(f"{where}: dist {kind!r} needs 'low' and 'high'")
    low, high = _number(where, "low", spec["low"]), _number(where, "high", spec["high"])
    if not low <= high:
        raise DistributionError(f"{where}: needs low <= high, got low={low:g}, high={high:g}")
    if kind == "loguniform" and low <= 0.0:
        raise DistributionError(f"{where}: dist 'loguniform' needs 0 < low, got low={low:g}")
    return Distribution(kind, {"low": low, "high": high})


def _normal(where: str, spec: dict[str, Any]) -> Distribution:
    for key in ("mean", "std"):
        if key not in spec:
            raise DistributionError(f"{where}: dist 'normal' needs 'mean' and 'std'")
    mean, std = _number(where, "mean", spec["mean"]), _number(where, "std", spec["std"])
    if std < 0.0:
        raise DistributionError(f"{where}: std must be >= 0, got {std:g}")
    low = _number(where, "low", spec["low"]) if "low" in spec else -math.inf
    high = _number(where, "high", spec["high"]) if "high" in spec else math.inf
    if not (low <= mean + 6 * std and high >= mean - 6 * std and low <= high):
        raise DistributionError(f"{where}: truncation [{low:g}, {high:g}] leaves (almost) no mass")
    return Distribution("normal", {"mean": mean, "std": std, "low": low, "high": high})


def _choice(where: str, spec: dict[str, Any]) -> Distribution:
    values = spec.get("values")
    if not isinstance(values, list) or not values:
        raise DistributionError(f"{where}: dist 'choice' needs a non-empty list 'values'")
    weights = spec.get("weights", [1.0] * len(values))
    if not isinstance(weights, list) or len(weights) != len(values):
        raise DistributionError(f"{where}: 'weights' must be a list as long as 'values' ({len(values)})")
    w = np.array([_number(where, "weights", x) for x in weights])
    if np.any(w < 0) or w.sum() <= 0:
        raise DistributionError(f"{where}: 'weights' must be >= 0 with a positive sum, got {weights}")
    return Distribution("choice", {"values": list(values), "weights": (w / w.sum()).tolist()})
