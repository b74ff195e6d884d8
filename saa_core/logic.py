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

``tests/test_logic_template.py`` checks every name in ``LOGIC_NAMES`` against this contract.
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable

from saa_core.baselines import ConstantBearingRule, FixedTurnRule
from saa_core.camera import PinholeCamera
from saa_core.params import SAAParams
from saa_core.readings import EnvelopeReading
from saa_core.supervisor import Command
from saa_core.types import Bearing, OwnState
from saa_core.variants import PRESETS as VARIANTS
from saa_core.variants import variant_factory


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
}
LOGIC_NAMES: tuple[str, ...] = tuple(_REGISTRY)


def make_logic(name: str, params: SAAParams, camera: PinholeCamera, **options) -> AvoidanceLogic:
    """A fresh rule by name (one per encounter); ``options`` go to the rule's constructor (baselines, variants)."""
    try:
        cls = _REGISTRY[name]
    except KeyError:
        raise ValueError(f"unknown avoidance logic {name!r}; known: {', '.join(LOGIC_NAMES)}") from None
    return cls(params, camera, **options)
