"""Single-aircraft tracks from an MIT LL uncorrelated encounter model, second by second, in SI.

The steps follow MIT LL's sampler (``em_sample.m``, ``dbn_sample.m``, ``resample_events.m``, ``dediscretize.m``,
``sample2track.m`` in Airspace-Encounter-Models/em-model-manned-bayes):

1. the initial network gives the bins of G, A, L, v, v-dot, h-dot, psi-dot (with the user's evidence);
2. every second the dynamic network draws the bins of v-dot, h-dot and psi-dot at t+1 from their parents at t;
   the network's v and L stay at their initial bins (the continuous speed and altitude move by integration);
3. a bin becomes a value uniformly inside it; a rate bin that straddles zero (e.g. -1.5..1.5 deg/s) means exactly
   zero, as MIT LL's ``zero_bins``; a value is re-drawn when its bin changes, and otherwise, with the file's
   ``resample_rates`` probability per second, re-drawn inside the same bin;
4. the values integrate at the model's 1 s step (forward Euler, as ``sample2track.m``): airspeed += v-dot,
   heading += psi-dot, altitude += h-dot, position += horizontal speed along the heading.

Physical limits (MIT LL's ``getDynamicLimits`` plus a fixed-wing floor): airspeed stays in [v_lo, v_hi], the 1st and
99th percentile bin edges of v given (G, A, L), v_lo at least ``MIN_FIXED_WING_KT``; the vertical rate never exceeds
``MAX_CLIMB_FRACTION`` of the airspeed. A track whose altitude leaves the model's altitude scope (the outer edges of
L's boundaries) is rejected and re-drawn, as MIT LL rejects tracks that hit the ground. Airspeed is taken as ground
speed (calm air), as MIT LL does. The heading starts at 0 (north); pairing rotates the track.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from study.airspace.model_file import EncounterModelFile, ModelFileError, read_model
from study.airspace.network import NetworkSampler
from study.errors import SAAStudyError
from study.units import FPM_M_S, FT_M, KT_M_S

MIN_FIXED_WING_KT = 30.0
MAX_CLIMB_FRACTION = 0.5  # |h-dot| <= half the airspeed: a 30 deg flight path, beyond any sustained GA climb
SPEED_PERCENTILES = (1.0, 99.0)
MAX_REJECTIONS = 1000
MODELS_DIR = Path(__file__).parent / "models"
MODELS = {  # short name -> packaged file
    "fwse": "uncor_1200only_fwse_v1p2.txt",
    "fwme": "uncor_1200only_fwme_v1p2.txt",
    "1200code": "uncor_1200code_v2p1.txt",
}
AIRSPACE_CLASSES = ("B", "C", "D", "O")  # values 1-4 of A (MIT LL ATC-348; "O": other, outside B/C/D)
LABELS = ("G", "A", "L", "v", "\\dot v", "\\dot h", "\\dot \\psi")
UNITS = {"v": KT_M_S, "\\dot v": KT_M_S, "\\dot h": FPM_M_S, "\\dot \\psi": np.pi / 180.0, "L": FT_M}


class TrackSamplingError(SAAStudyError):
    """Conditioning that the model cannot satisfy (names the model and the condition)."""


@dataclass(frozen=True)
class Conditioning:
    """Evidence for the initial network. Values are 1-based as in MIT LL's documents; ``altitude_ft`` fixes the
    initial altitude (and so the layer)."""

    airspace_class: str | None = None  # one of AIRSPACE_CLASSES
    altitude_layer: int | None = None  # 1-based bin of L
    geographic_domain: int | None = None  # 1-based bin of G
    altitude_ft: float | None = None


@dataclass(frozen=True)
class Track:
    """A sampled track at 1 s. NED positions relative to the start's ground point; altitude = -position[:, 2]."""

    t_s: np.ndarray
    position_ned_m: np.ndarray  # (N, 3)
    airspeed_m_s: np.ndarray
    heading_rad: np.ndarray
    vertical_rate_m_s: np.ndarray
    turn_rate_rad_s: np.ndarray
    acceleration_m_s2: np.ndarray
    initial_bins: tuple[int, ...] = field(default=())  # 1-based bins of the initial network (G, A, L, ...)

    @property
    def altitude_m(self) -> np.ndarray:
        return -self.position_ned_m[:, 2]

    def velocity_ned_m_s(self) -> np.ndarray:
        """(N, 3): horizontal speed along the heading, vertical rate up."""
        horiz = np.sqrt(np.maximum(self.airspeed_m_s**2 - self.vertical_rate_m_s**2, 0.0))
        return np.column_stack(
            [horiz * np.cos(self.heading_rad), horiz * np.sin(self.heading_rad), -self.vertical_rate_m_s]
        )


def model_path(name_or_path: str | Path) -> Path:
    """A packaged model's short name (``MODELS``) or file name, or a path."""
    s = str(name_or_path)
    if s in MODELS:
        return MODELS_DIR / MODELS[s]
    if (MODELS_DIR / s).is_file():
        return MODELS_DIR / s
    return Path(s)


def check_model(name_or_path: str | Path) -> Path:
    """The model file of a short name or path, parsed and validated now (``read_model``): a file that is not an MIT
    LL parameter file is refused at load, in one ``ModelFileError`` line, not on every worker. Parsed once per
    file version (~0.14 s)."""
    path = model_path(name_or_path)
    try:
        stat = path.stat()
    except OSError as exc:
        raise ModelFileError(f"{path}: cannot read the model file ({exc.strerror})") from None
    _parsed(str(path.resolve()), stat.st_mtime_ns, stat.st_size)
    return path


@functools.lru_cache(maxsize=8)
def _parsed(path: str, mtime_ns: int, size: int) -> UncorrelatedModel:
    try:
        return UncorrelatedModel(read_model(path))
    except ModelFileError:
        raise
    except (ValueError, IndexError, KeyError, TrackSamplingError) as exc:  # parsed, but its networks do not fit
        raise ModelFileError(f"{path}: not a usable MIT LL model file ({exc})") from None


class UncorrelatedModel:
    """A loaded uncorrelated model that samples tracks; thread-safe apart from the caller's ``Generator``."""

    def __init__(self, source: str | Path | EncounterModelFile, prior: str = "unit"):
        self.file = source if isinstance(source, EncounterModelFile) else read_model(model_path(source))
        if self.file.initial.labels != LABELS:
            raise TrackSamplingError(f"{self.file.path}: initial variables {self.file.initial.labels}, need {LABELS}")
        self.initial = NetworkSampler(self.file.initial, prior)
        self.transition = NetworkSampler(self.file.transition, prior)
        self.iG, self.iA, self.iL, self.iv, self.idv, self.idh, self.idpsi = range(7)
        edges = self.file.boundaries[self.iL]
        self.altitude_scope_ft = (float(edges[0]), float(edges[-1]))
        self.dynamic = tuple(t for t, _ in self.file.temporal_map)  # v-dot, h-dot, psi-dot (indices < 7)
        self._speed_limits: dict[tuple[int, int, int], tuple[float, float]] = {}

    # --- conditioning ---
    def layer_of(self, altitude_ft: float) -> int:
        """1-based altitude layer containing ``altitude_ft``."""
        lo, hi = self.altitude_scope_ft
        if not lo <= altitude_ft <= hi:
            raise TrackSamplingError(
                f"{self.file.path.name}: altitude {altitude_ft:.0f} ft outside the model's scope {lo:.0f}-{hi:.0f} ft"
            )
        return int(
            np.clip(
                np.searchsorted(self.file.boundaries[self.iL], altitude_ft, side="right"),
                1,
                self.file.initial.cardinality[self.iL],
            )
        )

    def evidence(self, cond: Conditioning) -> dict[int, int]:
        name = self.file.path.name
        ev: dict[int, int] = {}
        if cond.airspace_class is not None:
            if cond.airspace_class not in AIRSPACE_CLASSES:
                raise TrackSamplingError(
                    f"{name}: airspace_class {cond.airspace_class!r} not one of {', '.join(AIRSPACE_CLASSES)}"
                )
            ev[self.iA] = AIRSPACE_CLASSES.index(cond.airspace_class)
        layer = cond.altitude_layer
        if cond.altitude_ft is not None:
            from_alt = self.layer_of(cond.altitude_ft)
            if layer is not None and layer != from_alt:
                raise TrackSamplingError(f"{name}: altitude_ft {cond.altitude_ft} is not in layer {layer}")
            layer = from_alt
        for idx, value, what in (
            (self.iL, layer, "altitude_layer"),
            (self.iG, cond.geographic_domain, "geographic_domain"),
        ):
            if value is None:
                continue
            r = int(self.file.initial.cardinality[idx])
            if not 1 <= value <= r:
                raise TrackSamplingError(f"{name}: {what} {value} outside 1-{r}")
            ev[idx] = value - 1
        return ev

    def speed_limits_m_s(self, bins: np.ndarray) -> tuple[float, float]:
        """[v_lo, v_hi] for the initial (G, A, L): percentile bin edges of v's counts, fixed-wing floor."""
        key = (int(bins[self.iG]), int(bins[self.iA]), int(bins[self.iL]))
        if key not in self._speed_limits:
            net = self.file.initial
            counts = net.counts[self.iv][:, net.config_index(self.iv, bins)]
            edges = self.file.boundaries[self.iv]
            if counts.sum() <= 0:
                lo, hi = edges[0], edges[-1]
            else:
                cum = 100.0 * np.cumsum(counts) / counts.sum()
                lo = edges[int(np.argmax(cum >= SPEED_PERCENTILES[0]))]
                hi = edges[int(np.argmax(cum >= SPEED_PERCENTILES[1])) + 1]
            self._speed_limits[key] = (max(lo, MIN_FIXED_WING_KT) * KT_M_S, hi * KT_M_S)
        return self._speed_limits[key]

    # --- values ---
    def value(self, var: int, bin_index: int, rng: np.random.Generator) -> float:
        """SI value of a 0-based bin: uniform inside it; 0 in a bin straddling zero."""
        edges = self.file.boundaries[var]
        a, b = edges[bin_index], edges[bin_index + 1]
        if a < 0.0 < b:
            return 0.0
        return float(a + (b - a) * rng.random()) * UNITS[LABELS[var]]

    # --- tracks ---
    def sample_track(self, rng: np.random.Generator, duration_s: float, cond: Conditioning = Conditioning()) -> Track:
        """One track of ``duration_s`` (whole seconds) inside the altitude scope; rejection-sampled."""
        ev = self.evidence(cond)
        n = int(round(duration_s)) + 1
        if n < 2:
            raise TrackSamplingError(f"duration_s must be >= 1 s, got {duration_s}")
        for _ in range(MAX_REJECTIONS):
            track = self._one_track(rng, n, ev, cond.altitude_ft)
            if track is not None:
                return track
        raise TrackSamplingError(
            f"{self.file.path.name}: no track of {duration_s:.0f} s stayed inside {self.altitude_scope_ft} ft "
            f"in {MAX_REJECTIONS} draws with {cond}"
        )

    def sample_bins(self, rng: np.random.Generator, n_steps: int, evidence: dict[int, int]) -> np.ndarray:
        """(n_steps, 7) 0-based bins: the initial state, then one dynamic-network step per second."""
        x = np.zeros(len(self.file.transition.labels), dtype=int)
        x[:7] = self.initial.sample(rng, evidence)
        out = np.empty((n_steps, 7), dtype=int)
        out[0] = x[:7]
        draw = self.transition.draw
        pairs = self.file.temporal_map
        for k in range(1, n_steps):
            for _, nxt in pairs:
                x[nxt] = draw(nxt, x, rng)
            for now, nxt in pairs:
                x[now] = x[nxt]
            out[k] = x[:7]
        return out

    def _one_track(self, rng, n: int, ev: dict[int, int], altitude_ft: float | None) -> Track | None:
        bins = self.sample_bins(rng, n, ev)
        rates = self.file.resample_rates
        values = np.empty((n, 3))
        for c, var in enumerate(self.dynamic):
            values[0, c] = self.value(var, bins[0, var], rng)
            for k in range(1, n):
                if bins[k, var] != bins[k - 1, var] or rng.random() < rates[var]:
                    values[k, c] = self.value(var, bins[k, var], rng)
                else:
                    values[k, c] = values[k - 1, c]
        accel, climb, turn = values[:, 0], values[:, 1], values[:, 2]
        v_lo, v_hi = self.speed_limits_m_s(bins[0])
        alt_m = altitude_ft * FT_M if altitude_ft is not None else self.value(self.iL, bins[0, self.iL], rng)
        speed = np.empty(n)
        heading = np.empty(n)
        pos = np.zeros((n, 3))
        speed[0] = float(np.clip(self.value(self.iv, bins[0, self.iv], rng), v_lo, v_hi))
        heading[0] = 0.0
        pos[0, 2] = -alt_m
        climb = climb.copy()
        accel = accel.copy()
        for k in range(n):
            cap = MAX_CLIMB_FRACTION * speed[k]
            climb[k] = min(max(climb[k], -cap), cap)
            if k == n - 1:
                break
            v_next = speed[k] + accel[k]
            if not v_lo <= v_next <= v_hi:  # hold speed at a limit instead of crossing it
                v_next = min(max(v_next, v_lo), v_hi)
                accel[k] = v_next - speed[k]
            horiz = np.sqrt(speed[k] ** 2 - climb[k] ** 2)
            pos[k + 1, 0] = pos[k, 0] + horiz * np.cos(heading[k])
            pos[k + 1, 1] = pos[k, 1] + horiz * np.sin(heading[k])
            pos[k + 1, 2] = pos[k, 2] - climb[k]
            speed[k + 1] = v_next
            heading[k + 1] = heading[k] + turn[k]
        accel[-1] = 0.0
        lo, hi = self.altitude_scope_ft
        alt_ft = -pos[:, 2] / FT_M
        if alt_ft.min() < lo or alt_ft.max() > hi:
            return None
        return Track(
            t_s=np.arange(n, dtype=float),
            position_ned_m=pos,
            airspeed_m_s=speed,
            heading_rad=heading,
            vertical_rate_m_s=climb,
            turn_rate_rad_s=turn,
            acceleration_m_s2=accel,
            initial_bins=tuple(int(b) + 1 for b in bins[0]),
        )
