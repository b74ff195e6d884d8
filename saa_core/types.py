"""Inputs of the onboard algorithm: a bearing measurement and the own-ship state (see ``conventions``)."""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import Any, NamedTuple, TypeVar

import numpy as np

T = TypeVar("T")


def frozen_record(cls: type[T], values: dict[str, Any]) -> T:
    """An instance of the frozen dataclass ``cls`` from ``values``, which must name every field: the records built
    every frame (states, commands, estimates) skip the generated ``__init__``'s one ``object.__setattr__`` per
    field, about three times cheaper. Equal to ``cls(**values)`` (test)."""
    obj = object.__new__(cls)
    obj.__dict__.update(values)
    return obj


def replaced(record: T, **changes) -> T:
    """``dataclasses.replace(record, **changes)`` for a record whose ``__init__`` only stores its fields (no
    ``__post_init__``): built by ``frozen_record``, the instance dict filled once. ``changes`` must name fields of
    the record (callers pass literals)."""
    obj = object.__new__(type(record))
    values = obj.__dict__
    values.update(record.__dict__)
    values.update(changes)
    return obj


_F64 = np.dtype(np.float64)


def floats(value) -> list[float] | tuple[float, ...]:
    """The entries of a vector as Python floats: ``ndarray.tolist()`` for a 1-D float64 array (the per-frame case:
    a tenth of the cost of iterating it, the same values), else ``float`` of each entry."""
    if type(value) is np.ndarray and value.ndim == 1 and value.dtype == _F64:
        return value.tolist()
    return tuple(map(float, value))


def field_names(cls) -> frozenset[str]:
    return frozenset(f.name for f in fields(cls))


@dataclass(frozen=True)
class Bearing:
    """One intruder detection as bearings, after pixel-to-angle conversion (and undistortion).

    ``size_rad`` is the intruder's measured angular extent where the camera resolves it (NaN where it does not: a
    point-like blob). It is an image measurement, not range: the intruder's physical size is unknown onboard, so
    only its growth (looming, ``saa_core.looming``) carries information."""

    t_s: float
    azimuth_rad: float
    elevation_rad: float
    size_rad: float = math.nan


@dataclass(frozen=True)
class OwnState:
    """What the host's navigation system measures, in the frames of ``conventions``."""

    t_s: float
    position_ned_m: np.ndarray  # (3,)
    velocity_body_m_s: np.ndarray  # (3,) u, v, w
    roll_rad: float
    pitch_rad: float
    yaw_rad: float
    body_rates_rad_s: np.ndarray  # (3,) p, q, r


class TrueTraffic(NamedTuple):
    """The intruder's true state relative to the host (intruder minus host, NED, inertial): what cooperative
    surveillance (ADS-B-like) would tell the host exactly. Handed only to a logic that declares ``needs_truth``
    (``saa_core.oracle``); a vision-only logic never sees it."""

    relative_position_ned_m: tuple[float, float, float]
    relative_velocity_ned_m_s: tuple[float, float, float]
