"""A flight function that flies nothing (``bench_speed.py`` machinery check): every metric a fixed value.

Spec for the runner: ``noop_flight:fly`` with ``benchmarks/`` on the workers' ``PYTHONPATH``.
"""

from __future__ import annotations

from study.mc.flight import METRICS

_FIXED = {
    "outcome": "completed",
    "nmac": False,
    "lowc": False,
    "maneuvered": False,
    "n_avoid_intervals": 0,
    "n_switches": 0,
}


def fly(record: dict, arm: dict, seed: int) -> dict:
    return {key: _FIXED.get(key, 0.0) for key in METRICS}
