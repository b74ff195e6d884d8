"""Avoidance logics by name: the shipped ones (``saa_core.logic``) and a user's plug-ins, found once, at the boundary.

``[saa] logic`` in a scenario or study names one of
    - a shipped logic (``envelope``, ``fixed_turn``, ... : the enum ``schema.Logic``);
    - an entry point of the group ``saa.logics`` of an installed package (``turn_away``, as the worked example
      ``examples/saa-example-logic`` declares in its pyproject.toml);
    - a class by its import path, ``package.module:Class``.
A plug-in becomes a ``PluginLogic`` (its class checked against the interface of ``saa_core.logic``); its
parameters, ``[logic]`` in a scenario or ``logic.NAME`` in a study arm, are checked by the class's own declared
schema (``saa_core.logic.check_logic_options``). Every refusal is a one-line ``ScenarioError`` before any flight.
"""

from __future__ import annotations

import importlib
import importlib.metadata
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from saa_core.logic import check_logic_options, interface_problem
from study.encounter.schema import Logic, ScenarioError
from study.errors import SAAStudyError

ENTRY_POINT_GROUP = "saa.logics"


@dataclass(frozen=True)
class PluginLogic:
    """A user's logic: the name the file gave (an entry point or ``package.module:Class``) and its class."""

    name: str
    cls: type

    @property
    def value(self) -> str:  # spelled like a shipped Logic's value in stores, exports and reports
        return self.name

    def __str__(self) -> str:
        return self.name


def entry_point_names() -> tuple[str, ...]:
    return tuple(sorted(ep.name for ep in importlib.metadata.entry_points(group=ENTRY_POINT_GROUP)))


def _load_class(where: str, name: str):
    if ":" in name:
        module_name, _, attr = name.partition(":")
        try:
            module = importlib.import_module(module_name)
        except ImportError as exc:
            raise ScenarioError(f"{where} = {name!r}: cannot import {module_name!r} ({exc})") from None
        cls = getattr(module, attr, None)
        if cls is None:
            raise ScenarioError(f"{where} = {name!r}: module {module_name!r} has no {attr!r}")
        return cls
    found = [ep for ep in importlib.metadata.entry_points(group=ENTRY_POINT_GROUP) if ep.name == name]
    if not found:
        installed = ", ".join(entry_point_names()) or "none installed"
        raise ScenarioError(
            f"{where} = {name!r} is neither a shipped logic ({', '.join(Logic)}) nor an entry point of "
            f"group {ENTRY_POINT_GROUP!r} ({installed}) nor package.module:Class"
        )
    try:
        return found[0].load()
    except Exception as exc:  # a broken plug-in package: its own error, in one line
        raise ScenarioError(f"{where} = {name!r}: entry point {found[0].value!r} fails to load ({exc})") from None


def resolve_logic(where: str, name: Any) -> Logic | PluginLogic:
    """The logic ``name`` names: a shipped ``Logic``, or a checked ``PluginLogic``; ``where`` names the field
    (``"file.toml: [saa]: logic"``)."""
    if isinstance(name, Logic | PluginLogic):
        return name
    if not isinstance(name, str) or not name:
        raise ScenarioError(f"{where} = {name!r}; allowed {', '.join(Logic)}, an entry point or module:Class")
    if name in tuple(Logic):
        return Logic(name)
    cls = _load_class(where, name)
    problem = interface_problem(cls)
    if problem:
        raise ScenarioError(f"{where} = {name!r} does not implement the logic template: {problem}")
    return PluginLogic(name, cls)


def logic_options(where: str, logic: Logic | PluginLogic, options: Mapping[str, Any]) -> dict[str, Any]:
    """The ``[logic]`` parameters checked by the logic's declared schema (a plug-in's) with its defaults filled
    in; the shipped logics declare none."""
    if isinstance(logic, Logic):
        if options:
            raise ScenarioError(
                f"{where}: [logic] {', '.join(sorted(options))}: the shipped logic {logic.value!r} takes no "
                "[logic] parameters (they are for a plug-in's declared parameters)"
            )
        return {}
    try:
        return check_logic_options(logic.cls, options)
    except ValueError as exc:
        raise ScenarioError(f"{where}: [logic] {exc}") from None


class LogicFailed(SAAStudyError):
    """A user's logic raised: the run fails with this message (a study stores it; ``saa run`` prints it)."""


class GuardedLogic:
    """A plug-in's instance, its exceptions re-raised as ``LogicFailed`` naming the logic and the time."""

    def __init__(self, name: str, logic) -> None:
        self.name, self.logic = name, logic
        self.needs_truth = getattr(logic, "needs_truth", False) is True  # a plug-in may ask for truth, too

    def step(self, t_s, bearing, own, waypoint_ned_m, range_m=None, **truth):
        try:
            return self.logic.step(t_s, bearing, own, waypoint_ned_m, range_m, **truth)
        except Exception as exc:
            raise LogicFailed(f"logic {self.name!r} failed at t = {t_s:.2f} s: {type(exc).__name__}: {exc}") from exc


def guarded(logic: Logic | PluginLogic, instance):
    """A plug-in's instance behind ``GuardedLogic``; a shipped logic's as it is (its errors are bugs of this
    tool and keep their own traceback)."""
    return GuardedLogic(logic.name, instance) if isinstance(logic, PluginLogic) else instance


def logic_class(logic: Logic | PluginLogic):
    """What ``saa_core.logic.make_logic`` builds: a shipped logic's name, or the plug-in's class."""
    return logic.cls if isinstance(logic, PluginLogic) else logic.value
