"""The full simulated state of one aircraft, in SI units and the frames of ``saa_core.conventions``."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from saa_core.types import OwnState, frozen_record


@dataclass(frozen=True)
class AircraftState:
    t_s: float
    position_ned_m: np.ndarray  # (3,)
    velocity_ned_m_s: np.ndarray  # (3,) inertial velocity
    velocity_body_m_s: np.ndarray  # (3,) u, v, w (inertial velocity in body axes)
    roll_rad: float
    pitch_rad: float
    yaw_rad: float
    body_rates_rad_s: np.ndarray  # (3,) p, q, r
    airspeed_m_s: float
    alpha_rad: float
    beta_rad: float

    @property
    def altitude_m(self) -> float:
        """Height above the local origin (NED z is down)."""
        return -float(self.position_ned_m[2])

    def own_state(self) -> OwnState:
        """The subset the onboard algorithm sees (a perfect navigation system); every frame, so the record's dict
        is written out (every field of ``OwnState``, test)."""
        d = self.__dict__
        return frozen_record(
            OwnState,
            {
                "t_s": d["t_s"],
                "position_ned_m": d["position_ned_m"],
                "velocity_body_m_s": d["velocity_body_m_s"],
                "roll_rad": d["roll_rad"],
                "pitch_rad": d["pitch_rad"],
                "yaw_rad": d["yaw_rad"],
                "body_rates_rad_s": d["body_rates_rad_s"],
            },
        )
