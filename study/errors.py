"""Project error types: one base class, so callers can catch everything the study raises on purpose."""

from __future__ import annotations


class SAAStudyError(Exception):
    """Base of every error the study raises deliberately."""


class PropertyCatalogError(SAAStudyError):
    """A JSBSim property named in ``study.world.flight.properties`` does not exist in the loaded model (typo or wrong
    model)."""


class AircraftDiverged(SAAStudyError):
    """A simulated aircraft left its flyable state: NaN state, ground contact, stall/spin or runaway rates."""

    def __init__(self, aircraft_name: str, t_s: float, reason: str):
        self.aircraft_name = aircraft_name
        self.t_s = t_s
        self.reason = reason
        super().__init__(f"{aircraft_name} diverged at t = {t_s:.2f} s: {reason}")
