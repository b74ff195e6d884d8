"""Encounters at a designed closest approach: an uncorrelated-model intruder track paired with the host's straight
planned path, with importance-sampled miss distances (after MIT LL's em-pairing-uncor-importancesampling).

Geometry (``pair``): the host flies north at ``host_speed_m_s`` from the origin at ``host_altitude_m``. A time of
closest approach t_ca is drawn (whole seconds, uniform); the intruder track is rotated about its point at t_ca so
that its heading there is the sampled relative heading psi, then translated so that at t_ca it sits ``hmd_m`` from
the host, perpendicular to the horizontal relative velocity of the segment after t_ca (so t_ca is where the straight
relative motion is closest), on the side given by the sign of hmd, and ``vmd_m`` above it. As in MIT LL's pairing,
psi is drawn with density proportional to the relative speed |v_int - v_host| (faster closure, more encounters), and
each encounter carries the heading-averaged relative speed ``flux_weight_m_s`` (their ``vrelnorm``): encounters with
faster intruders happen more often per unit time. Rates weight by ``weight * flux_weight_m_s`` (self-normalised).

Miss distances: nominal (``Nominal``) HMD uniform on [-hmd_max, hmd_max] and VMD uniform on [-vmd_max, vmd_max],
MIT LL's nominal; proposal (``Proposal``) piecewise uniform on bins with chosen proportions, more mass near NMAC.
``weight`` = nominal density / proposal density of (HMD, VMD), exact, mean 1 under the proposal. Tracks that leave
the altitude scope after the vertical shift, or start closer than ``min_initial_range_m``, are re-drawn with the same
miss distances, so the weight stays the exact density ratio of the miss distances.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from study.airspace.uncor import Conditioning, Track, TrackSamplingError, UncorrelatedModel
from study.units import FT_M

MAX_GEOMETRY_DRAWS = 200


@dataclass(frozen=True)
class PiecewiseUniform:
    """A density on ``edges`` with relative ``proportions`` per bin (probability mass, not height)."""

    edges: tuple[float, ...]
    proportions: tuple[float, ...]

    def __post_init__(self):
        e, p = np.asarray(self.edges, float), np.asarray(self.proportions, float)
        if e.size != p.size + 1 or np.any(np.diff(e) <= 0) or np.any(p < 0) or p.sum() <= 0:
            raise ValueError(
                f"piecewise uniform: need increasing edges and one proportion >= 0 per bin, got "
                f"{self.edges} / {self.proportions}"
            )

    def _mass(self) -> np.ndarray:
        p = np.asarray(self.proportions, float)
        return p / p.sum()

    def sample(self, rng: np.random.Generator) -> float:
        e = np.asarray(self.edges, float)
        b = int(rng.choice(len(self.proportions), p=self._mass()))
        return float(e[b] + (e[b + 1] - e[b]) * rng.random())

    def pdf(self, x: float) -> float:
        e = np.asarray(self.edges, float)
        if not e[0] <= x <= e[-1]:
            return 0.0
        b = int(min(np.searchsorted(e, x, side="right") - 1, len(self.proportions) - 1))
        return float(self._mass()[b] / (e[b + 1] - e[b]))

    def probability(self, lo: float, hi: float) -> float:
        """P(lo <= X <= hi), closed form."""
        e, m = np.asarray(self.edges, float), self._mass()
        overlap = np.clip(np.minimum(e[1:], hi) - np.maximum(e[:-1], lo), 0.0, None)
        return float(np.sum(m * overlap / np.diff(e)))


def uniform(half_width: float) -> PiecewiseUniform:
    return PiecewiseUniform((-half_width, half_width), (1.0,))


@dataclass(frozen=True)
class MissDistances:
    """Nominal and proposal distributions of HMD and VMD (m, signed)."""

    hmd_nominal: PiecewiseUniform = field(default_factory=lambda: uniform(2000 * FT_M))
    vmd_nominal: PiecewiseUniform = field(default_factory=lambda: uniform(300 * FT_M))
    # MIT LL's FWSE example: proportions 1 1 5 5 1 1 on HMD +-(0, 500, 1000, 2000) ft and VMD +-(0, 100, 200, 300) ft
    hmd_proposal: PiecewiseUniform = field(
        default_factory=lambda: PiecewiseUniform(
            tuple(x * FT_M for x in (-2000, -1000, -500, 0, 500, 1000, 2000)), (1, 1, 5, 5, 1, 1)
        )
    )
    vmd_proposal: PiecewiseUniform = field(
        default_factory=lambda: PiecewiseUniform(
            tuple(x * FT_M for x in (-300, -200, -100, 0, 100, 200, 300)), (1, 1, 5, 5, 1, 1)
        )
    )

    def __post_init__(self):
        for nom, prop, what in (
            (self.hmd_nominal, self.hmd_proposal, "hmd"),
            (self.vmd_nominal, self.vmd_proposal, "vmd"),
        ):
            if prop.edges[0] > nom.edges[0] or prop.edges[-1] < nom.edges[-1]:
                raise ValueError(f"{what}: the proposal must cover the nominal support")

    def sample(self, rng: np.random.Generator) -> tuple[float, float, float]:
        """(hmd_m, vmd_m, weight = nominal / proposal density)."""
        h, v = self.hmd_proposal.sample(rng), self.vmd_proposal.sample(rng)
        w = (self.hmd_nominal.pdf(h) * self.vmd_nominal.pdf(v)) / (self.hmd_proposal.pdf(h) * self.vmd_proposal.pdf(v))
        return h, v, w

    def nominal_probability(self, horizontal_m: float, vertical_m: float) -> float:
        """P(|HMD| < horizontal_m and |VMD| < vertical_m) under the nominal, closed form (independent dimensions);
        with the NMAC cylinder (``study.encounter.metrics``) the designed-NMAC probability."""
        return self.hmd_nominal.probability(-horizontal_m, horizontal_m) * self.vmd_nominal.probability(
            -vertical_m, vertical_m
        )


@dataclass(frozen=True)
class PairingDesign:
    host_speed_m_s: float = 20.0
    host_altitude_m: float = 300.0
    tca_s: tuple[int, int] = (50, 70)  # inclusive range of whole seconds
    after_tca_s: int = 30
    min_initial_range_m: float = 500.0
    miss: MissDistances = field(default_factory=MissDistances)
    conditioning: Conditioning = field(default_factory=Conditioning)  # the host's layer is added if none is given


@dataclass(frozen=True)
class Encounter:
    """One designed encounter. The host starts at the origin heading north; the intruder track is placed."""

    tca_s: float
    hmd_m: float  # signed: > 0 intruder to the right of the relative velocity
    vmd_m: float  # intruder above host at t_ca
    relative_heading_rad: float  # intruder heading at t_ca minus host heading
    weight: float  # nominal / proposal density of (hmd, vmd)
    flux_weight_m_s: float  # heading-averaged relative speed (encounter rate factor)
    host_speed_m_s: float
    host_altitude_m: float
    intruder: Track

    def host_position_ned_m(self, t_s: np.ndarray) -> np.ndarray:
        t = np.asarray(t_s, float)
        return np.column_stack([self.host_speed_m_s * t, np.zeros_like(t), np.full_like(t, -self.host_altitude_m)])


def relative_speed(host_m_s: float, intruder_h_m_s: float, vertical_rel_m_s: float, psi_rad) -> np.ndarray:
    return np.sqrt(
        (intruder_h_m_s * np.cos(psi_rad) - host_m_s) ** 2
        + (intruder_h_m_s * np.sin(psi_rad)) ** 2
        + vertical_rel_m_s**2
    )


def sample_relative_heading(rng, host_m_s: float, intruder_h_m_s: float, vertical_rel_m_s: float) -> float:
    """psi with density proportional to the relative speed (rejection, as MIT LL)."""
    top = relative_speed(host_m_s, intruder_h_m_s, vertical_rel_m_s, math.pi)
    while True:
        psi = (rng.random() - 0.5) * 2.0 * math.pi
        if rng.random() * top <= relative_speed(host_m_s, intruder_h_m_s, vertical_rel_m_s, psi):
            return psi


def place(
    track: Track, k: int, psi_rad: float, hmd_m: float, vmd_m: float, host_speed_m_s: float, host_altitude_m: float
) -> Track:
    """Rotate and translate ``track`` so that at sample k it meets the host (north at host_speed) as designed."""
    rot = psi_rad - track.heading_rad[k]
    c, s = math.cos(rot), math.sin(rot)
    rel = track.position_ned_m - track.position_ned_m[k]
    north = c * rel[:, 0] - s * rel[:, 1]
    east = s * rel[:, 0] + c * rel[:, 1]
    t_ca = track.t_s[k]
    horiz = math.sqrt(max(track.airspeed_m_s[k] ** 2 - track.vertical_rate_m_s[k] ** 2, 0.0))
    v_rel = np.array([horiz * math.cos(psi_rad) - host_speed_m_s, horiz * math.sin(psi_rad)])
    norm = float(np.hypot(*v_rel))
    perp = np.array([-v_rel[1], v_rel[0]]) / norm if norm > 1e-9 else np.array([0.0, 1.0])
    offset = hmd_m * perp
    pos = np.column_stack(
        [
            north + host_speed_m_s * t_ca + offset[0],
            east + offset[1],
            rel[:, 2] - (host_altitude_m + vmd_m),
        ]
    )
    return replace(track, position_ned_m=pos, heading_rad=track.heading_rad + rot)


def pair(model: UncorrelatedModel, design: PairingDesign, rng: np.random.Generator) -> Encounter:
    """One encounter: miss distances from the proposal, then geometry draws until a track fits."""
    hmd, vmd, w = design.miss.sample(rng)
    cond = design.conditioning
    if cond.altitude_layer is None and cond.altitude_ft is None:
        cond = replace(cond, altitude_layer=model.layer_of(design.host_altitude_m / FT_M))
    lo_ft, hi_ft = model.altitude_scope_ft
    for _ in range(MAX_GEOMETRY_DRAWS):
        k = int(rng.integers(design.tca_s[0], design.tca_s[1] + 1))
        track = model.sample_track(rng, k + design.after_tca_s, cond)
        horiz = math.sqrt(max(track.airspeed_m_s[k] ** 2 - track.vertical_rate_m_s[k] ** 2, 0.0))
        dz = track.vertical_rate_m_s[k]
        psi = sample_relative_heading(rng, design.host_speed_m_s, horiz, dz)
        placed = place(track, k, psi, hmd, vmd, design.host_speed_m_s, design.host_altitude_m)
        alt_ft = placed.altitude_m / FT_M
        start_range = float(np.hypot(*placed.position_ned_m[0, :2]))
        if alt_ft.min() >= lo_ft and alt_ft.max() <= hi_ft and start_range >= design.min_initial_range_m:
            grid = np.linspace(-math.pi, math.pi, 361)[:-1]
            flux = float(relative_speed(design.host_speed_m_s, horiz, dz, grid).mean())
            return Encounter(float(k), hmd, vmd, psi, w, flux, design.host_speed_m_s, design.host_altitude_m, placed)
    raise TrackSamplingError(
        f"no intruder track fits the design {design} (hmd {hmd:.0f} m, vmd {vmd:.0f} m) in {MAX_GEOMETRY_DRAWS} draws"
    )


def sample_encounters(model: UncorrelatedModel, design: PairingDesign, seed: int, n: int) -> list[Encounter]:
    """``n`` encounters, each from its own child of ``SeedSequence(seed)`` (reproducible one by one)."""
    children = np.random.SeedSequence(seed).spawn(n)
    return [pair(model, design, np.random.default_rng(c)) for c in children]
