"""More target-free sky for a profile's false-track count: the calibration's measurement, extended and pooled.

`saa sensor calibrate` counts false-track onsets on ``--sky-frames`` target-free 256 px window frames per background
(0.263 full-frame hours for 300 000). Zero onsets in E hours bound the rate by 3.69 / E at 95 %, so showing the
published 1.7 per hour needs E >= 2.2 h (2.5 M window frames). This runs further chunks of the same measurement
(``calibration.measure_false_alarms``: the same sky, detector, scene changes and onset counting; fresh seeds), one
JSON line per chunk (its seed, the ladder, the onsets at every rung and the settings the count depends on) so an
interrupted run resumes:

    python -m study.world.sensing.calibration.false_track_count --background blue_sky --frames 2200000 --out
    ft_blue_sky.jsonl

``load_extra`` reads such files for ``saa sensor calibrate --false-track-counts`` (pooled before the threshold is
chosen) and ``saa sensor false-tracks`` (what that pooling would pick, without re-calibrating); a file whose
background, settings or ladder is not the calibration's, or a chunk counted twice, is a one-line error.
"""

from __future__ import annotations

import argparse
import json
import shlex
import sys
from pathlib import Path

import numpy as np

from study.world.sensing.calibration.calibrate import (
    CHUNK_FRAMES,
    TAU_LADDER,
    ExtraCounts,
    count_settings,
    exposure_h,
    measure_false_alarms,
    sky_seeds,
)
from study.world.sensing.calibration.sensor_fit import FalseAlarmMeasurement
from study.world.sensing.imaging.scene import BACKGROUNDS
from study.world.sensing.sensor_profile import load_profile


def chunk_seed(seed: int, background: str, chunk: int) -> np.random.SeedSequence:
    return np.random.SeedSequence([seed, BACKGROUNDS.index(background), chunk])


def stream_id(seed: np.random.SeedSequence) -> tuple[int, ...]:
    """The identity of the random stream a seed starts (two equal ids would count the same sky twice)."""
    return tuple(int(w) for w in seed.generate_state(4))


def read_counts(path: Path) -> list[tuple[int, dict]]:
    """(line number, chunk row) of a counts file, each checked against this calibration's ladder and settings."""
    rows = []
    settings = count_settings()
    for n, line in enumerate(Path(path).read_text().splitlines(), 1):
        if not line.strip():
            continue
        where = f"{path}:{n}"
        try:
            row = json.loads(line)
            row = {
                **row,
                "background": str(row["background"]),
                "seed": int(row["seed"]),
                "chunk": int(row["chunk"]),
                "frames": int(row["frames"]),
                "taus": [float(t) for t in row["taus"]],
                "onsets": [int(k) for k in row["onsets"]],
            }
        except (ValueError, KeyError, TypeError) as exc:
            raise ValueError(f"{where}: not a chunk line of this tool ({exc})") from None
        if min(row["seed"], row["chunk"]) < 0 or not 1 <= row["frames"] <= 10**12:  # a seed names a stream >= 0
            raise ValueError(f"{where}: seed and chunk must be integers >= 0, frames 1 .. 1e12")
        if row["background"] not in BACKGROUNDS:
            raise ValueError(f"{where}: background {row['background']!r} must be one of {', '.join(BACKGROUNDS)}")
        if len(row["taus"]) != len(TAU_LADDER) or not np.allclose(row["taus"], TAU_LADDER, rtol=0.0, atol=1e-9):
            raise ValueError(
                f"{where}: taus must be the calibration's ladder ({TAU_LADDER[0]:g} to "
                f"{TAU_LADDER[-1]:g} step {TAU_LADDER[1] - TAU_LADDER[0]:g}, {len(TAU_LADDER)} rungs)"
            )
        if len(row["onsets"]) != len(TAU_LADDER) or min(row["onsets"]) < 0 or row["frames"] < 1:
            raise ValueError(f"{where}: onsets must be {len(TAU_LADDER)} counts >= 0 and frames >= 1")
        theirs = row.get("settings")
        if not isinstance(theirs, dict):
            raise ValueError(f"{where}: settings missing (window, detector and scene of the count)")
        for key, mine in settings.items():
            if theirs.get(key) != mine:
                raise ValueError(f"{where}: settings.{key} is {theirs.get(key)!r}, the calibration's is {mine!r}")
        rows.append((n, row))
    return rows


def load_extra(paths: list, own_seeds: dict | None = None) -> dict:
    """background -> ``ExtraCounts`` of the chunks in ``paths``; ``own_seeds`` (background -> SeedSequence, the
    calibration's own skies, ``calibration.sky_seeds``) and every chunk must be distinct random streams."""
    seen = {stream_id(s): f"the calibration's own {bg} sky" for bg, s in (own_seeds or {}).items()}
    frames, onsets, files, chunks = {}, {}, {}, {}
    for path in paths:
        rows = read_counts(path)
        if not rows:
            raise ValueError(f"{path}: no chunk lines")
        for n, row in rows:
            bg = row["background"]
            key = stream_id(chunk_seed(row["seed"], bg, row["chunk"]))
            if key in seen:
                raise ValueError(
                    f"{path}:{n}: chunk {row['chunk']} of seed {row['seed']} ({bg}) is already counted in {seen[key]}"
                )
            seen[key] = f"{path}:{n}"
            frames[bg] = frames.get(bg, 0) + row["frames"]
            onsets[bg] = onsets.get(bg, 0) + np.asarray(row["onsets"], int)
            if str(path) not in files.setdefault(bg, []):
                files[bg].append(str(path))
            chunks[bg] = chunks.get(bg, 0) + 1
    return {
        bg: ExtraCounts(
            FalseAlarmMeasurement(frames[bg], exposure_h(frames[bg]), TAU_LADDER.copy(), onsets[bg]),
            tuple(files[bg]),
            chunks[bg],
        )
        for bg in frames
    }


def profile_own(prof) -> tuple[dict, dict]:
    """(background -> the profile's own count as a FalseAlarmMeasurement, background -> its sky seed if the
    profile's regenerate command names one): what further counts pool with."""
    own = {}
    for bg, m in (prof.false_tracks_measured or {}).items():
        frames, onsets = m.own()
        own[bg] = FalseAlarmMeasurement(frames, exposure_h(frames), np.asarray(m.ladder_tau), np.asarray(onsets, int))
    words = shlex.split(prof.regenerate)
    seeds = sky_seeds(int(words[words.index("--seed") + 1])) if "--seed" in words[:-1] else {}
    return own, seeds


def ladder_report(
    background: str,
    m: FalseAlarmMeasurement,
    budget_per_hour: float,
    profile_tau: float | None,
    *,
    rule: str,
    rungs: int = 4,
) -> list[str]:
    """The ladder around the threshold the rule picks on ``m``, that threshold, its rate and 95 % interval."""
    try:
        tau = m.threshold_for(budget_per_hour, rule)
    except ValueError as exc:
        return [f"{background}: {exc}"]
    i = int(np.argmin(np.abs(m.taus - tau)))
    j = i if profile_tau is None else int(np.argmin(np.abs(m.taus - profile_tau)))
    lines = [f"  pooled: {m.frames} window frames, {m.exposure_h:.3f} full-frame h"]
    lines.append(f"  {'tau':>6} {'onsets':>7} {'per h':>7}  95 %")
    for k in range(max(0, min(i, j) - rungs), min(len(m.taus), max(i, j) + rungs + 1)):
        rate, c, lo, hi = m.rate(m.taus[k])
        mark = ("  <- rule" if k == i else "") + ("  <- profile" if k == j and profile_tau is not None else "")
        lines.append(f"  {m.taus[k]:>6.2f} {c:>7d} {rate:>7.2f}  [{lo:.2f}, {hi:.2f}]{mark}")
    rate, c, lo, hi = m.rate(tau)
    lines.append(
        f"  threshold {tau:.2f} (budget {budget_per_hour:g}/h, {rule} rule): {c} false tracks, "
        f"{rate:.2f} per hour, 95 % [{lo:.2f}, {hi:.2f}]"
    )
    return lines


def done_chunks(path: Path, background: str, seed: int) -> list[dict]:
    if not path.exists():
        return []
    return [row for _, row in read_counts(path) if row["background"] == background and row["seed"] == seed]


def run(background: str, frames: int, out: Path, seed: int, progress=print) -> list[dict]:
    """Fly chunks until ``frames`` extra window frames are stored in ``out`` (resuming what is there)."""
    rows = done_chunks(out, background, seed)
    chunk = len(rows)
    while sum(r["frames"] for r in rows) < frames:
        measurement, _ = measure_false_alarms(background, CHUNK_FRAMES, chunk_seed(seed, background, chunk))
        row = {
            "background": background,
            "seed": seed,
            "chunk": chunk,
            "frames": int(measurement.frames),
            "taus": [float(t) for t in TAU_LADDER],
            "onsets": [int(k) for k in measurement.onsets],
            "settings": count_settings(),
        }
        with out.open("a") as f:
            f.write(json.dumps(row) + "\n")
        rows.append(row)
        chunk += 1
        progress(f"{background}: chunk {chunk}, {sum(r['frames'] for r in rows)} extra frames")
    return rows


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m study.world.sensing.calibration.false_track_count", description=__doc__.splitlines()[0]
    )
    parser.add_argument("--profile", default="realistic", help="the profile whose own count the chunks pool with")
    parser.add_argument("--background", choices=BACKGROUNDS, required=True)
    parser.add_argument("--frames", type=int, required=True, help="extra target-free window frames to count")
    parser.add_argument("--out", type=Path, required=True, help="per-chunk counts (JSON lines), resumed if present")
    parser.add_argument("--seed", type=int, default=11)
    args = parser.parse_args(argv)
    if args.frames < 0:
        print(f"false_track_count: --frames must be >= 0, got {args.frames}", file=sys.stderr)
        return 2
    try:
        prof = load_profile(args.profile)
        own, seeds = profile_own(prof)
        run(args.background, args.frames, args.out, args.seed)
        extra = load_extra([args.out], seeds)[args.background]
    except (ValueError, OSError) as exc:
        print(f"false_track_count: {exc}", file=sys.stderr)
        return 2
    pooled = own[args.background].pooled(extra.measurement) if args.background in own else extra.measurement
    print(
        f"{args.out}: {extra.chunks} chunks, {extra.measurement.frames} window frames, pooled with profile "
        f"{prof.name!r}'s own count:"
    )
    print(
        "\n".join(
            ladder_report(
                args.background,
                pooled,
                prof.false_track_budget_per_hour,
                prof.threshold.get(args.background),
                rule=prof.false_track_rule,
            )
        )
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
