"""The one rule that keeps the engine's clock and the aircraft's clocks together.

The engine steps once per camera frame and advances each JSBSim aircraft by that frame's length in whole
physics steps (``JSBSimAircraft.advance`` rounds to steps). A frame rate that does not divide the physics rate
rounds every frame, and the clocks drift apart (at 7 Hz and 120 Hz a frame is 17 steps, 0.1417 s instead of
0.1429 s: 19.83 s of flight per 20 s of encounter). Such a rate is refused where a scenario or a study arm is
validated, with the rates that would work.
"""

from __future__ import annotations

from study.errors import SAAStudyError


class FrameRateError(SAAStudyError, ValueError):
    """A camera frame rate that does not divide the physics rate."""


def allowed_frame_rates(physics_rate_hz: float, low_hz: float = 1.0) -> list[float]:
    """The frame rates of at least ``low_hz`` that divide ``physics_rate_hz`` (physics / k, k = 1, 2, ...)."""
    rates, k = [], 1
    while physics_rate_hz / k >= low_hz:
        rates.append(physics_rate_hz / k)
        k += 1
    return rates


def check_frame_rate(physics_rate_hz: float, frame_rate_hz: float, where: str, field: str = "frame_rate_hz") -> None:
    """Raise ``FrameRateError`` (one line naming ``where``) unless ``physics_rate_hz / frame_rate_hz`` is a whole
    number of steps."""
    steps = physics_rate_hz / frame_rate_hz
    if round(steps) < 1 or abs(steps - round(steps)) > 1e-9 * steps:
        shown = ", ".join(f"{r:g}" for r in allowed_frame_rates(physics_rate_hz, 4.0) if (2 * r).is_integer())
        raise FrameRateError(
            f"{where} {field} = {frame_rate_hz:g} does not divide the physics rate {physics_rate_hz:g} Hz "
            f"(a frame must be a whole number of physics steps, or the clocks drift); allowed e.g. {shown}"
        )
