"""The avoidance-logic template: what every onboard avoidance rule takes and returns, and the registry of rules.

Every rule (the paper's envelope ``Supervisor`` and the baselines of ``saa_core.baselines``) is flown through the
same call, once per camera frame, so a study can swap rules on identical encounters::

    logic = make_logic("fixed_turn", params, camera)
    cmd = logic.step(t_s, bearing, own, waypoint_ned_m, range_m=None)

Inputs (frames and signs of ``saa_core.conventions``, SI units)
    t_s             simulation time of this frame, s; finite and non-decreasing across calls.
    bearing         this frame's detection as a ``Bearing`` (azimuth/elevation in the body frame, rad), or None
                    when nothing was detected. A NaN or out-of-view bearing is a dropped detection (counted in
                    ``Command.n_dropped``), never an error and never a NaN command.
    own             ``OwnState``: NED position (m), body velocity (m/s), 3-2-1 attitude (rad), body rates p, q, r
                    (rad/s). Must be finite.
    waypoint_ned_m  (3,) return waypoint P^d in NED, m (used by rules that return, e.g. the envelope's RETURN).
    range_m         None (the paper's vision-only case) or the true intruder range in m (a stress-test oracle);
                    rules that have no use for it validate it and ignore it. Non-finite or <= 0 raises ValueError.
    truth           keyword, only for a rule whose class declares ``needs_truth = True`` (the oracle ceiling,
                    ``saa_core.oracle``): a ``TrueTraffic``, the intruder's true relative position and velocity.
                    The engine passes it to such a rule alone; every other rule's call is unchanged. Such a rule
                    needs no camera track: it ignores ``bearing`` (drop and gate counters stay 0), reports IDLE
                    without ``truth`` and never DONE, and q/q_dot are the true bearing and its rate.

Output: ``saa_core.supervisor.Command``, every field present, with
    - ``pitch_rate_rad_s`` and ``yaw_rate_rad_s`` finite always, within ``params.pitch_rate_limit_rad_s`` and
      ``params.yaw_rate_limit_rad_s`` (``saturated`` says a limit was hit);
    - ``active`` True only when the rule flies its own rates (then the aircraft follows them instead of the path
      follower), and both rates exactly 0.0 when it is False;
    - ``mode``: IDLE (no track), MONITOR (watching a track), AVOID/RETURN (flying own rates), DONE (the intruder
      was lost this frame; the next frame starts from IDLE); ``active`` is True exactly in AVOID and RETURN.
      A rule that flies a manoeuvre after the loss (``saa_core.readings``) reports RETURN with
      ``returning_after_loss`` True instead, from the frame of the loss on (then ``q`` may be NaN: no track);
    - telemetry (``q``, ``q_dot``: the estimator's bearing and rate, or NaN without a track; envelope fields
      ``radius_rad``, ``q_n``, ``e``, ... NaN where the rule has no envelope) and the drop/gate counters.

``tests/test_logic_template.py`` checks every name in ``LOGIC_NAMES``, and the worked plug-in example, against this
contract.

A user's own logic (a plug-in, docs/api.md; worked example: ``examples/saa-example-logic``) is a class with
    - ``interface_version = LOGIC_INTERFACE_VERSION``: the version of this contract it was written for; a
      different number is refused before any flight (the contract changed under it);
    - ``parameters``: a tuple of ``LogicParameter``, the options its constructor takes, each with its default
      and allowed values; a scenario's ``[logic]`` table is checked against it (``check_logic_options``);
    - ``__init__(self, params: SAAParams, camera: PinholeCamera, **options)`` and ``step`` as above.
It is named in a scenario or study as ``[saa] logic = "package.module:Class"`` or by the name of an entry point
in the group ``saa.logics`` (``study.encounter.logics`` finds it). ``template_command`` builds a ``Command``
that fills the telemetry a rule has no use for, and ``validate_step_inputs`` makes the checks every ``step``
makes.
"""

from __future__ import annotations

import inspect
import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, Protocol, runtime_checkable

import numpy as np

from saa_core.baselines import ConstantBearingRule, FixedTurnRule
from saa_core.camera import PinholeCamera
from saa_core.oracle import OracleTurnRule
from saa_core.params import SAAParams
from saa_core.readings import EnvelopeReading
from saa_core.supervisor import Command, Mode, validate_step_inputs
from saa_core.types import Bearing, OwnState
from saa_core.variants import PRESETS as VARIANTS
from saa_core.variants import variant_factory

__all__ = [
    "LOGIC_INTERFACE_VERSION",
    "LOGIC_NAMES",
    "AvoidanceLogic",
    "LogicParameter",
    "check_logic_options",
    "interface_problem",
    "make_logic",
    "template_command",
    "validate_step_inputs",
]


@runtime_checkable
class AvoidanceLogic(Protocol):
    """One onboard avoidance rule; see the module docstring for the contract of ``step``."""

    def step(
        self, t_s: float, bearing: Bearing | None, own: OwnState, waypoint_ned_m, range_m: float | None = None
    ) -> Command: ...


_REGISTRY = {
    "envelope": EnvelopeReading,  # the paper's dynamic safety envelope (a Supervisor; post-end reading by params)
    "fixed_turn": FixedTurnRule,
    "constant_bearing": ConstantBearingRule,
    # Variants that attack the measured failure causes (saa_core.variants, docs/method-variants.md).
    **{name: variant_factory(name) for name in VARIANTS},
    # The ceiling: the intruder's true state (``truth``), not a vision logic (saa_core.oracle).
    "oracle_turn": OracleTurnRule,
}
LOGIC_NAMES: tuple[str, ...] = tuple(_REGISTRY)


def make_logic(name: str | type, params: SAAParams, camera: PinholeCamera, **options) -> AvoidanceLogic:
    """A fresh rule by name, or of a plug-in class (one per encounter); ``options`` go to the rule's constructor
    (baselines, variants, a plug-in's declared parameters)."""
    if inspect.isclass(name):
        return name(params, camera, **options)
    try:
        cls = _REGISTRY[name]
    except KeyError:
        raise ValueError(f"unknown avoidance logic {name!r}; known: {', '.join(LOGIC_NAMES)}") from None
    return cls(params, camera, **options)


# --- plug-in logics ------------------------------------------------------------------------------------------------

# Version of the contract above. Raised when a change would break a logic written against it (a new required
# input, a changed Command field); a plug-in declares the version it was written for.
LOGIC_INTERFACE_VERSION = 1


@dataclass(frozen=True)
class LogicParameter:
    """One constructor option a logic declares: name (units in it), default, allowed range or choices, meaning.
    The kind is the default's type (float, int, bool or str); an int is accepted for a float."""

    name: str
    default: float | int | bool | str
    low: float = -math.inf
    high: float = math.inf
    choices: tuple[str, ...] = ()
    doc: str = ""

    @property
    def allowed(self) -> str:
        if isinstance(self.default, bool):
            return "true or false"
        if isinstance(self.default, str):
            return "one of " + ", ".join(self.choices) if self.choices else "a string"
        kind = "an integer" if isinstance(self.default, int) else "a number"
        return f"{kind} in {self.low:g} .. {self.high:g}"

    def check(self, value: Any) -> Any:
        """``value`` as the constructor takes it; ``ValueError`` (one line, naming the parameter) otherwise."""
        default = self.default
        if isinstance(default, bool):
            ok = isinstance(value, bool)
        elif isinstance(default, str):
            ok = isinstance(value, str) and (not self.choices or value in self.choices)
        elif isinstance(value, bool) or not isinstance(value, int | float):
            ok = False
        else:
            integer = isinstance(default, int)
            ok = math.isfinite(value) and self.low <= value <= self.high and (not integer or value == int(value))
            value = int(value) if integer and ok else float(value) if ok else value
        if not ok:
            raise ValueError(f"{self.name} = {value!r} is not allowed; it must be {self.allowed}")
        return value


def interface_problem(cls: Any) -> str:
    """Why ``cls`` does not implement the plug-in interface (one line), or "" when it does."""
    if not inspect.isclass(cls):
        return f"{cls!r} is not a class"
    version = getattr(cls, "interface_version", None)
    if version != LOGIC_INTERFACE_VERSION:
        return (
            f"{cls.__qualname__}.interface_version = {version!r}; this tool speaks version "
            f"{LOGIC_INTERFACE_VERSION} of the logic template (saa_core.logic)"
        )
    declared = getattr(cls, "parameters", None)
    if not isinstance(declared, tuple) or not all(isinstance(p, LogicParameter) for p in declared):
        return f"{cls.__qualname__}.parameters must be a tuple of saa_core.logic.LogicParameter"
    names = [p.name for p in declared]
    if len(set(names)) != len(names):
        return f"{cls.__qualname__}.parameters names a parameter twice: {', '.join(names)}"
    step = getattr(cls, "step", None)
    if not callable(step):
        return f"{cls.__qualname__} has no step(t_s, bearing, own, waypoint_ned_m, range_m=None) method"
    try:
        inspect.signature(step).bind(None, 0.0, None, None, None, range_m=None)
    except TypeError:
        return f"{cls.__qualname__}.step does not take (t_s, bearing, own, waypoint_ned_m, range_m=None)"
    return ""


def check_logic_options(cls: Any, options: Mapping[str, Any]) -> dict[str, Any]:
    """Every declared parameter of the plug-in ``cls``, from ``options`` or its default; ``ValueError`` (one line)
    for an undeclared name or a value its declaration refuses."""
    declared = {p.name: p for p in cls.parameters}
    unknown = sorted(set(options) - set(declared))
    if unknown:
        known = ", ".join(declared) or "none"
        raise ValueError(f"{cls.__qualname__} has no parameter {', '.join(unknown)}; its parameters: {known}")
    return {name: p.check(options[name]) if name in options else p.default for name, p in declared.items()}


_NO_TRACK = (math.nan, math.nan)


def template_command(
    t_s: float,
    mode: Mode,
    pitch_rate_rad_s: float = 0.0,
    yaw_rate_rad_s: float = 0.0,
    *,
    q=_NO_TRACK,
    q_dot=_NO_TRACK,
    saturated: bool = False,
    consecutive_misses: int = 0,
    n_dropped: int = 0,
    n_gated: int = 0,
) -> Command:
    """A ``Command`` that meets the template for a rule without an envelope: ``active`` from ``mode`` (AVOID,
    RETURN), both rates 0.0 unless active, envelope telemetry NaN."""
    active = mode in (Mode.AVOID, Mode.RETURN)
    nan2 = np.full(2, math.nan)
    return Command(
        t_s=t_s,
        mode=mode,
        active=active,
        pitch_rate_rad_s=float(pitch_rate_rad_s) if active else 0.0,
        yaw_rate_rad_s=float(yaw_rate_rad_s) if active else 0.0,
        saturated=bool(saturated) and active,
        radius_rad=math.nan,
        a_rad=math.nan,
        b_rad=math.nan,
        ellipse_active=False,
        q=np.asarray(q, dtype=float),
        q_dot=np.asarray(q_dot, dtype=float),
        q_n=nan2,
        e=nan2.copy(),
        de_dt_hat=nan2.copy(),
        q_d=nan2.copy(),
        forward_in_envelope=False,
        consecutive_misses=consecutive_misses,
        n_dropped=n_dropped,
        n_gated=n_gated,
    )
