"""Named sensor profiles: the statistical detector's parameters fitted to the image pipeline
(``study/world/sensing/profiles/``).

A profile file ``study/world/sensing/profiles/<name>.toml`` is written by ``saa sensor calibrate`` and read here; a
scenario or study
selects it with ``[sensor] profile = "<name>"`` and ``background = "blue_sky" | "clutter"``. Layout:

    [profile]            name, description, provenance, the command that regenerates it, calibration numbers:
                         fx_px (the resolution it was fitted at), visibility_m, markov_persistence,
                         acquisition_frames, false-track duration and speed, dropout bursts, and
                         shape: the target the calibration drew ("ellipse", the default, or "faithful": the
                         head-on silhouettes; the classes' height_m is then the equivalent height area / span)
    [persistence]        optional: the Markov persistence per background (else markov_persistence for both)
    [false_tracks_per_hour]  per background: the rate the statistical detector flies (measured at the threshold)
    [false_tracks_measured.<background>]  optional: the measurement behind it (frames, full-frame hours, onsets,
                         exact Poisson 95 % interval, onsets at a ladder of thresholds; with pooled_files,
                         pooled_chunks, pooled_frames, own_frames, own_ladder_onsets if further counts were pooled)
    [threshold]          the detector's test-statistic threshold per background (record of the operating point)
    [class.<name>]       span_m, height_m, contrast (inherent C0), and per background {p50 = ..., scale = ...}:
                         the logistic P(detect) = 1 / (1 + exp(-(ln x - ln p50) / scale)) of the target's
                         contrast-weighted area x = (span / R fx) (height / R fx) |C(R)| (px^2): an unresolved
                         target's integrated signal, which is what a small-target detector sees

Every number is checked on reading; a bad one is a one-line error naming the file and field. A profile is chosen
by name from the registry of the files in ``PROFILE_DIR`` (``profile_names``), as an aircraft is from
``study.world.flight.aircraft_registry``: a name is never a path.
"""

from __future__ import annotations

import math
import re
import tomllib
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

from study.errors import SAAStudyError

PROFILE_DIR = Path(__file__).resolve().parent / "profiles"
BACKGROUNDS = ("blue_sky", "clutter")
KOSCHMIEDER = 3.912  # -ln(0.02): meteorological visibility is where contrast falls to 2 %

FALSE_TRACK_RULES = ("upper", "point")  # which rate the thresholds keep within the budget (sensor_fit)
TARGET_SHAPES = ("ellipse", "faithful")  # the target the calibration drew (study.world.sensing.calibration.calibrate)
NAME_PATTERN = re.compile(r"[A-Za-z0-9][A-Za-z0-9_-]*")


class SensorProfileError(SAAStudyError, ValueError):
    """A profile name that is not in the registry, or a profile file that does not follow the layout (names the
    file and the field)."""


def profile_names() -> tuple[str, ...]:
    """The registry: every profile shipped in ``PROFILE_DIR``."""
    return tuple(sorted(p.stem for p in PROFILE_DIR.glob("*.toml") if NAME_PATTERN.fullmatch(p.stem)))


def profile_path(name: str) -> Path:
    """The file of a registered profile; ``SensorProfileError`` for anything else (paths, unknown names)."""
    known = profile_names()
    if not isinstance(name, str) or not NAME_PATTERN.fullmatch(name) or name not in known:
        raise SensorProfileError(
            f"sensor profile {name!r} not found in {PROFILE_DIR}; known: {', '.join(known) or 'none'} (a name of "
            "the registry, not a path)"
        )
    return PROFILE_DIR / f"{name}.toml"


@dataclass(frozen=True)
class ClassModel:
    name: str
    span_m: float
    height_m: float
    contrast: float
    p50: dict  # background -> contrast-weighted size (px) at P = 0.5
    scale: dict  # background -> logistic scale in ln x


@dataclass(frozen=True)
class FalseTrackMeasurement:
    frames: int
    exposure_h: float  # full-frame hours
    onsets: int
    low_per_hour: float
    high_per_hour: float
    ladder_tau: tuple[float, ...]
    ladder_onsets: tuple[int, ...]
    # when further counts were pooled (study.world.sensing.calibration.false_track_count): their files, chunks and
    # frames, and the
    # calibration's own count apart; else the numbers above are the calibration's own
    pooled_files: tuple[str, ...] = ()
    pooled_chunks: int = 0
    pooled_frames: int = 0
    own_frames: int = 0
    own_ladder_onsets: tuple[int, ...] = ()

    def own(self) -> tuple[int, tuple[int, ...]]:
        """(frames, onsets at every rung) of the calibration's own count."""
        return (self.own_frames, self.own_ladder_onsets) if self.pooled_files else (self.frames, self.ladder_onsets)


@dataclass(frozen=True)
class SensorProfile:
    name: str
    fx_px: float
    visibility_m: float
    markov_persistence: float
    acquisition_frames: int
    false_tracks_per_hour: dict
    false_track_mean_duration_s: float
    false_track_speed_px_s: float
    dropout_burst_rate_hz: float
    dropout_burst_mean_s: float
    classes: tuple[ClassModel, ...]
    path: str
    threshold: dict  # background -> the image detector's threshold (used by the in-the-loop image pipeline)
    false_tracks_measured: dict = None  # background -> FalseTrackMeasurement (absent in hand-written profiles)
    false_track_budget_per_hour: float = math.nan  # the budget the thresholds were set for
    false_track_rule: str = "point"  # which rate the thresholds keep within it (profiles before the rule: point)
    persistence: dict = None  # background -> Markov persistence ([persistence]; else markov_persistence for all)
    regenerate: str = ""  # the command that wrote it
    shape: str = "ellipse"  # the target the calibration drew: one ellipse, or the faithful head-on silhouette

    def persistence_for(self, background: str) -> float:
        return (self.persistence or {}).get(background, self.markov_persistence)

    def class_for_span(self, span_m: float) -> ClassModel:
        """The class whose span is nearest (in ratio) to the intruder's."""
        return min(self.classes, key=lambda c: abs(math.log(span_m / c.span_m)))

    def signal(self, cls: ClassModel, span_m: float, range_m: float, fx_px: float) -> float:
        """Contrast-weighted apparent area ``x = (span fx / R) (height fx / R) |C0| exp(-3.912 R / V)`` (px^2); the
        class's height scales with the intruder's span."""
        size = span_m / range_m * fx_px
        height = size * cls.height_m / cls.span_m
        return size * height * abs(cls.contrast) * math.exp(-KOSCHMIEDER * range_m / self.visibility_m)

    def probability(self, cls: ClassModel, background: str, x: float) -> float:
        if x <= 0.0:
            return 0.0
        z = (math.log(x) - math.log(cls.p50[background])) / cls.scale[background]
        return 1.0 / (1.0 + math.exp(-z)) if z >= 0.0 else math.exp(z) / (1.0 + math.exp(z))

    def range_at(self, cls: ClassModel, background: str, probability: float, fx_px: float | None = None) -> float:
        """Range (m) at which a head-on target of the class is detected with ``probability`` (bisection)."""
        fx = self.fx_px if fx_px is None else fx_px
        lo, hi = 1.0, 100_000.0
        for _ in range(100):
            mid = math.sqrt(lo * hi)
            if self.probability(cls, background, self.signal(cls, cls.span_m, mid, fx)) >= probability:
                lo = mid
            else:
                hi = mid
        return lo


def _number(path: str, field: str, value, lo: float, hi: float) -> float:
    ok = isinstance(value, int | float) and not isinstance(value, bool) and lo <= value <= hi
    if not ok:
        raise SensorProfileError(f"{path}: {field} must be a number in [{lo:g}, {hi:g}], got {value!r}")
    return float(value)


def _table(path: str, field: str, value, required: bool = True) -> dict:
    if value is None and not required:
        return {}
    if not isinstance(value, dict):
        what = "missing" if value is None else f"must be a table, got {value!r}"
        raise SensorProfileError(f"{path}: [{field}] {what}")
    return value


def _text(path: str, field: str, value, default: str) -> str:
    if value is None:
        return default
    if not isinstance(value, str):
        raise SensorProfileError(f"{path}: {field} must be a string, got {value!r}")
    return value


PROFILE_KEYS = (  # [profile]: a typo of an optional number would otherwise fly its default
    "name",
    "description",
    "source",
    "generated_utc",
    "regenerate",
    "shape",
    "fx_px",
    "visibility_m",
    "markov_persistence",
    "acquisition_frames",
    "false_track_mean_duration_s",
    "false_track_speed_px_s",
    "dropout_burst_rate_hz",
    "dropout_burst_mean_s",
    "false_track_budget_per_hour",
    "false_track_rule",
)
TABLES = ("profile", "persistence", "false_tracks_per_hour", "false_tracks_measured", "threshold", "class")


def _known(path: str, where: str, table: dict, allowed: tuple[str, ...]) -> None:
    unknown = sorted(set(table) - set(allowed))
    if unknown:
        raise SensorProfileError(f"{path}: {where} unknown field(s) {unknown}; allowed {', '.join(allowed)}")


def parse_profile(data: dict, path: str) -> SensorProfile:
    _known(path, "<top level>", data, TABLES)
    head = _table(path, "profile", data.get("profile"))
    _known(path, "[profile]", head, PROFILE_KEYS)
    for key in ("description", "source", "generated_utc"):
        _text(path, f"profile.{key}", head.get(key), "")
    fth = _table(path, "false_tracks_per_hour", data.get("false_tracks_per_hour"))
    classes_table = _table(path, "class", data.get("class"))
    _known(path, "[false_tracks_per_hour]", fth, BACKGROUNDS)
    for key in ("threshold", "persistence", "false_tracks_measured"):
        _known(path, f"[{key}]", _table(path, key, data.get(key), required=False), BACKGROUNDS)
    classes = [_class(path, cname, table) for cname, table in classes_table.items()]
    if not classes:
        raise SensorProfileError(f"{path}: at least one [class.<name>] table is required")
    g = head.get
    return SensorProfile(
        name=_text(path, "profile.name", g("name"), Path(path).stem),
        fx_px=_number(path, "profile.fx_px", g("fx_px"), 1.0, 1e6),
        visibility_m=_number(path, "profile.visibility_m", g("visibility_m"), 100.0, 1e7),
        markov_persistence=_number(path, "profile.markov_persistence", g("markov_persistence"), 0.0, 0.999),
        acquisition_frames=int(_number(path, "profile.acquisition_frames", g("acquisition_frames"), 0, 1000)),
        false_tracks_per_hour={
            bg: _number(path, f"false_tracks_per_hour.{bg}", fth.get(bg), 0.0, 1e6) for bg in BACKGROUNDS
        },
        false_track_mean_duration_s=_number(
            path, "profile.false_track_mean_duration_s", g("false_track_mean_duration_s"), 0.01, 3600.0
        ),
        false_track_speed_px_s=_number(path, "profile.false_track_speed_px_s", g("false_track_speed_px_s"), 0.0, 1e4),
        dropout_burst_rate_hz=_number(path, "profile.dropout_burst_rate_hz", g("dropout_burst_rate_hz", 0.0), 0.0, 100),
        dropout_burst_mean_s=_number(path, "profile.dropout_burst_mean_s", g("dropout_burst_mean_s", 0.1), 0.01, 600),
        classes=classes,
        path=path,
        threshold={
            bg: _number(path, f"threshold.{bg}", t, 0.0, 1e3)
            for bg, t in data.get("threshold", {}).items()
            if bg in BACKGROUNDS
        },
        false_track_budget_per_hour=_number(
            path, "profile.false_track_budget_per_hour", g("false_track_budget_per_hour", math.nan), 0.0, 1e6
        )
        if "false_track_budget_per_hour" in head
        else math.nan,
        persistence={
            bg: _number(path, f"persistence.{bg}", r, 0.0, 0.999)
            for bg, r in data.get("persistence", {}).items()
            if bg in BACKGROUNDS
        },
        false_track_rule=_choice(path, "profile.false_track_rule", g("false_track_rule", "point"), FALSE_TRACK_RULES),
        regenerate=_text(path, "profile.regenerate", g("regenerate"), ""),
        shape=_choice(path, "profile.shape", g("shape", "ellipse"), TARGET_SHAPES),
        false_tracks_measured={
            bg: _measurement(path, bg, table) for bg, table in data.get("false_tracks_measured", {}).items()
        },
    )


def _class(path: str, cname: str, table) -> ClassModel:
    """One ``[class.<name>]`` table."""
    table = _table(path, f"class.{cname}", table)
    _known(path, f"[class.{cname}]", table, ("span_m", "height_m", "contrast", *BACKGROUNDS))
    p50, scale = {}, {}
    for bg in BACKGROUNDS:
        if bg not in table:
            raise SensorProfileError(f"{path}: class.{cname}.{bg} missing (backgrounds: {', '.join(BACKGROUNDS)})")
        _known(path, f"[class.{cname}.{bg}]", _table(path, f"class.{cname}.{bg}", table[bg]), ("p50", "scale"))
        p50[bg] = _number(path, f"class.{cname}.{bg}.p50", table[bg].get("p50"), 1e-6, 1e6)
        scale[bg] = _number(path, f"class.{cname}.{bg}.scale", table[bg].get("scale"), 1e-3, 100.0)
    return ClassModel(
        cname,
        _number(path, f"class.{cname}.span_m", table.get("span_m"), 0.1, 100.0),
        _number(path, f"class.{cname}.height_m", table.get("height_m"), 0.01, 100.0),
        _number(path, f"class.{cname}.contrast", table.get("contrast"), -1.0, 10.0),
        p50,
        scale,
    )


def _choice(path: str, field: str, value, allowed: tuple[str, ...]) -> str:
    if not isinstance(value, str) or value not in allowed:
        raise SensorProfileError(f"{path}: {field} = {value!r}; allowed {', '.join(allowed)}")
    return value


MEASURED_KEYS = (
    "frames",
    "exposure_h",
    "onsets",
    "low_per_hour",
    "high_per_hour",
    "ladder_tau",
    "ladder_onsets",
    "pooled_files",
    "pooled_chunks",
    "pooled_frames",
    "own_frames",
    "own_ladder_onsets",
)


def _measurement(path: str, bg: str, table) -> FalseTrackMeasurement:
    if bg not in BACKGROUNDS or not isinstance(table, dict):
        raise SensorProfileError(f"{path}: false_tracks_measured.{bg} must be a table, one of {', '.join(BACKGROUNDS)}")
    f = f"false_tracks_measured.{bg}"
    _known(path, f"[{f}]", table, MEASURED_KEYS)
    taus, counts = table.get("ladder_tau", []), table.get("ladder_onsets", [])
    if not isinstance(taus, list) or not isinstance(counts, list) or len(taus) != len(counts):
        raise SensorProfileError(f"{path}: {f}.ladder_tau and ladder_onsets must be lists of the same length")
    return FalseTrackMeasurement(
        frames=int(_number(path, f"{f}.frames", table.get("frames"), 1, 1e12)),
        exposure_h=_number(path, f"{f}.exposure_h", table.get("exposure_h"), 1e-9, 1e9),
        onsets=int(_number(path, f"{f}.onsets", table.get("onsets"), 0, 1e12)),
        low_per_hour=_number(path, f"{f}.low_per_hour", table.get("low_per_hour"), 0.0, 1e9),
        high_per_hour=_number(path, f"{f}.high_per_hour", table.get("high_per_hour"), 0.0, 1e9),
        ladder_tau=tuple(_number(path, f"{f}.ladder_tau", t, 0.0, 1e3) for t in taus),
        ladder_onsets=tuple(int(_number(path, f"{f}.ladder_onsets", c, 0, 1e12)) for c in counts),
        **_pooled(path, f, table, len(counts)),
    )


def _pooled(path: str, f: str, table: dict, rungs: int) -> dict:
    if "pooled_files" not in table:
        return {}
    files, own = table["pooled_files"], table.get("own_ladder_onsets")
    if not isinstance(files, list) or not all(isinstance(p, str) for p in files):
        raise SensorProfileError(f"{path}: {f}.pooled_files must be a list of file names")
    if not isinstance(own, list) or len(own) != rungs:
        raise SensorProfileError(f"{path}: {f}.own_ladder_onsets must be a list as long as ladder_tau ({rungs})")
    return {
        "pooled_files": tuple(files),
        "pooled_chunks": int(_number(path, f"{f}.pooled_chunks", table.get("pooled_chunks"), 1, 1e9)),
        "pooled_frames": int(_number(path, f"{f}.pooled_frames", table.get("pooled_frames"), 1, 1e12)),
        "own_frames": int(_number(path, f"{f}.own_frames", table.get("own_frames"), 1, 1e12)),
        "own_ladder_onsets": tuple(int(_number(path, f"{f}.own_ladder_onsets", c, 0, 1e12)) for c in own),
    }


@lru_cache(maxsize=16)
def load_profile(name: str) -> SensorProfile:
    """The registered profile ``name`` (``profile_path``; cached: Monte Carlo studies read it for every
    encounter)."""
    path = profile_path(name)
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError) as exc:
        raise SensorProfileError(f"{path}: cannot read the profile ({exc})") from None
    return parse_profile(data, str(path))
