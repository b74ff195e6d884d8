"""``saa sensor calibrate --name NAME``: fit a sensor profile to the image pipeline; ``saa sensor show NAME``;
``saa sensor false-tracks --counts FILE...``: a profile's false-track count pooled with further counts."""

from __future__ import annotations

import dataclasses
import json
import shlex
import sys
import tomllib
from pathlib import Path

import numpy as np

from study.world.flight.vehicle import FlightModel
from study.world.sensing.sensor_profile import (
    BACKGROUNDS,
    FALSE_TRACK_RULES,
    PROFILE_DIR,
    TARGET_SHAPES,
    load_profile,
    parse_profile,
)


def register(sub) -> None:
    p = sub.add_parser(
        "sensor",
        help="calibrate or show a sensor profile (study/world/sensing/profiles/<name>.toml)",
        description="Sensor profiles: the statistical detector fitted to the image-level CMO-HMM "
        "pipeline (docs/sensor.md).",
    )
    actions = p.add_subparsers(dest="action", metavar="ACTION")
    _register_calibrate(actions)
    _register_readers(actions)
    p.set_defaults(func=lambda args: (p.print_help(), 0)[1])


def _register_calibrate(actions) -> None:
    c = actions.add_parser("calibrate", help="fly synthetic approaches through the image pipeline and fit a profile")
    c.add_argument("--name", required=True, help="profile name: writes study/world/sensing/profiles/<name>.toml")
    c.add_argument("--approaches", type=int, default=8, help="approaches per class and background (default 8)")
    c.add_argument(
        "--sky-frames",
        type=int,
        default=300_000,
        help="target-free 256 px window frames per background on which false tracks are counted "
        "(default 300000: 0.26 full-frame hours)",
    )
    c.add_argument(
        "--false-tracks-per-hour",
        type=float,
        default=1.7,
        help="false-track budget per full-frame hour that sets the threshold: the lowest whose rate "
        "(--false-track-rule) is within it (default 1.7, Lai et al. 2011)",
    )
    c.add_argument(
        "--false-track-rule",
        choices=FALSE_TRACK_RULES,
        default="upper",
        help="upper (default): the measured rate's exact 95 %% upper bound is within the budget, so the "
        "budget is demonstrated (no false track counted needs 3.69 / budget full-frame hours: pool "
        "counts with --false-track-counts); point: the measured rate itself",
    )
    c.add_argument(
        "--shape",
        choices=TARGET_SHAPES,
        default="ellipse",
        help="the target the approaches draw: ellipse (default; what 'realistic' was fitted on: one "
        "ellipse of span x height) or faithful (the head-on silhouettes of "
        "study/world/sensing/imaging/silhouette.py: Cessna 172S 3.89 m^2, Aerosonde-class UAV 0.118 m^2)",
    )
    c.add_argument("--workers", type=int, default=1, help="processes for the two backgrounds' sky frames (1 or 2)")
    c.add_argument("--seed", type=int, default=1)
    c.add_argument("--out", default=None, help="write here instead of study/world/sensing/profiles/<name>.toml")
    c.add_argument("--records", default=None, help="also save the approaches' per-frame records here (.npz)")
    c.add_argument(
        "--replace",
        action="store_true",
        help="replace an existing profile of that name (every study that names it then flies the new one)",
    )
    c.add_argument(
        "--false-track-counts",
        nargs="+",
        default=[],
        metavar="FILE",
        help="further false-track counts (python -m study.world.sensing.calibration.false_track_count, JSON "
        "lines) added to the calibration's own per background before the threshold and rate are chosen",
    )
    c.set_defaults(func=_calibrate)


def _register_readers(actions) -> None:
    """false-tracks, show and compare: the commands that read a profile."""
    f = actions.add_parser(
        "false-tracks",
        help="a profile's own false-track count pooled with further counts: the "
        "ladder near the threshold, the threshold the rule picks, its rate",
    )
    f.add_argument("--profile", default="realistic", help="sensor profile (default realistic)")
    f.add_argument(
        "--counts",
        nargs="+",
        required=True,
        metavar="FILE",
        help="counts of python -m study.world.sensing.calibration.false_track_count (JSON lines)",
    )
    f.add_argument(
        "--false-tracks-per-hour",
        type=float,
        default=None,
        help="budget of the threshold rule (default: the profile's)",
    )
    f.add_argument(
        "--false-track-rule",
        choices=FALSE_TRACK_RULES,
        default=None,
        help="the threshold rule (default: the profile's; see saa sensor calibrate --help)",
    )
    f.set_defaults(func=_false_tracks)
    s = actions.add_parser("show", help="print a profile's ranges at P(detect) 0.5 and 0.9 per class and background")
    s.add_argument("name")
    s.set_defaults(func=_show)
    m = actions.add_parser(
        "compare",
        help="fly encounters with the image pipeline in the loop and with the "
        "statistical detector; compare detection range and NMAC",
    )
    m.add_argument("--profile", default="realistic", help="sensor profile (default realistic)")
    m.add_argument("--background", default="blue_sky", choices=("blue_sky", "clutter"))
    m.add_argument("--encounters", type=int, default=50)
    m.add_argument("--scenario", default="paper-1-head-on", help="base scenario (host, aircraft, SAA, dynamics)")
    m.add_argument("--dynamics", default=None, choices=("jsbsim", "kinematic"), help="override the dynamics")
    m.add_argument("--seed", type=int, default=7)
    m.add_argument("--json", default=None, help="append the per-encounter results here (JSON lines)")
    m.set_defaults(func=_compare)


def _calibrate(args) -> int:
    # lazy, off `saa --help` (import cost, -X importtime: OpenCV ~1.2 s, sensor params ~40 ms)
    from study.world.sensing.calibration.calibrate import calibrate, profile_toml, sky_seeds
    from study.world.sensing.calibration.false_track_count import load_extra
    from study.world.sensing.sensor_params import SensorParams

    problem = _calibration_numbers(args)
    out, problem = (None, problem) if problem else _calibration_outputs(args, PROFILE_DIR)
    if problem:
        print(f"saa sensor calibrate: {problem}", file=sys.stderr)
        return 2
    fx = SensorParams().camera().fx_px
    command = regenerate_command(args)
    try:
        extra = load_extra(args.false_track_counts, sky_seeds(args.seed))
        cal = calibrate(
            fx,
            args.approaches,
            args.sky_frames,
            args.seed,
            args.false_tracks_per_hour,
            progress=lambda m: print(m, flush=True),
            workers=args.workers,
            extra=extra,
            rule=args.false_track_rule,
            shape=args.shape,
        )
    except (ValueError, OSError) as exc:
        print(f"saa sensor calibrate: {exc}", file=sys.stderr)
        return 2
    description = "calibrated on the image pipeline, paper camera 1920 x 1080, 110 deg"
    if args.shape == "faithful":
        description += "; faithful head-on silhouettes (Cessna 172S 3.89 m^2, Aerosonde-class UAV 0.118 m^2)"
    text = profile_toml(cal, args.name, command, description)

    from study.outputs import write_output

    parse_profile(tomllib.loads(text), str(out))  # what we write must read back
    write_output(out, lambda tmp: tmp.write_text(text), "sensor profile")
    print(f"wrote {out}")
    if args.records:
        arrays = {f"{c}.{b}.{f}": getattr(r, f) for (c, b), r in cal.records.items() for f in r.__annotations__}
        write_output(args.records, lambda tmp: np.savez_compressed(tmp, **arrays), "--records")
        print(f"wrote {args.records}")
    return 0


def _calibration_numbers(args) -> str | None:
    """The first refused value of the command line, as its message (None: all fine)."""
    for flag, value, lo in (
        ("--approaches", args.approaches, 1),
        ("--sky-frames", args.sky_frames, 500),
        ("--workers", args.workers, 1),
    ):
        if value < lo:
            return f"{flag} must be >= {lo}, got {value}"
    if args.workers > min(2, cores()):  # one process per background
        return f"--workers = {args.workers}: allowed 1..{min(2, cores())}"
    if not args.false_tracks_per_hour > 0.0:
        return "--false-tracks-per-hour must be > 0"
    if not args.name.replace("_", "").replace("-", "").isalnum():
        return f"--name must be letters, digits, - or _, got {args.name!r}"
    return None


def _calibration_outputs(args, profile_dir: Path) -> tuple[Path, str | None]:
    """The profile file to write and the refusal, if any (before any approach is flown): never over the inputs
    (further counts, the shipped profiles other than ``--name``), never over an existing profile without
    ``--replace`` (every study naming it would silently fly the new one), ``--records`` not over the profile."""
    from study.outputs import OutputError, plan_outputs

    out = Path(args.out) if args.out else profile_dir / f"{args.name}.toml"
    existing = [p for p in profile_dir.glob("*.toml") if p.resolve() != out.resolve() or not args.replace]
    if out.exists() and not args.replace:
        return out, f"{out}: the profile exists (studies fly it); pass --replace to replace it, or choose --name/--out"
    if args.records and not args.records.endswith(".npz"):
        return out, f"{args.records}: --records must end in .npz"
    try:
        plan_outputs([*args.false_track_counts, *existing], {"--out profile": out, "--records": args.records})
    except OutputError as exc:
        return out, str(exc)
    return out, None


def cores() -> int:
    from study.cli.mc import cores as mc_cores

    return mc_cores()


def regenerate_command(args) -> str:
    """The provenance line: every option that determines the profile, none that only names an output
    (``--out``, ``--records``) or the machine (``--workers``), so anyone can re-run it from the repository root."""
    parts = [
        "saa sensor calibrate",
        "--name",
        shlex.quote(args.name),
        "--approaches",
        str(args.approaches),
        "--sky-frames",
        str(args.sky_frames),
        "--false-tracks-per-hour",
        f"{args.false_tracks_per_hour:g}",
        "--false-track-rule",
        getattr(args, "false_track_rule", "upper"),
        "--seed",
        str(args.seed),
    ]
    if getattr(args, "shape", "ellipse") != "ellipse":  # recorded only off the default: old commands stay as they are
        parts += ["--shape", args.shape]
    if getattr(args, "false_track_counts", None):
        parts += ["--false-track-counts", *(shlex.quote(str(p)) for p in args.false_track_counts)]
    return " ".join(parts)


def _false_tracks(args) -> int:
    # lazy, off `saa --help` (import cost, -X importtime: OpenCV ~1.2 s)
    from study.world.sensing.calibration.false_track_count import ladder_report, load_extra, profile_own

    try:
        prof = load_profile(args.profile)
        own, seeds = profile_own(prof)
        extra = load_extra(args.counts, seeds)
    except (ValueError, OSError) as exc:
        print(f"saa sensor false-tracks: {exc}", file=sys.stderr)
        return 2
    budget = prof.false_track_budget_per_hour if args.false_tracks_per_hour is None else args.false_tracks_per_hour
    if not budget > 0.0:
        print(
            f"saa sensor false-tracks: the budget must be > 0 per hour, got {budget:g} (give --false-tracks-per-hour)",
            file=sys.stderr,
        )
        return 2
    for bg in sorted(set(own) | set(extra), key=BACKGROUNDS.index):
        m, x = own.get(bg), extra.get(bg)
        head = f"{bg}: own {m.frames if m else 0} window frames"
        if x is not None:
            m = m.pooled(x.measurement) if m else x.measurement
            head += f" + {x.measurement.frames} from {x.chunks} chunks of {', '.join(x.files)}"
        print(head)
        rule = prof.false_track_rule if args.false_track_rule is None else args.false_track_rule
        print("\n".join(ladder_report(bg, m, budget, prof.threshold.get(bg), rule=rule)))
    return 0


def _show(args) -> int:
    try:
        prof = load_profile(args.name)
    except ValueError as exc:
        print(f"saa sensor show: {exc}", file=sys.stderr)
        return 2
    rho = ", ".join(f"{bg} {prof.persistence_for(bg):.3f}" for bg in BACKGROUNDS)
    print(
        f"{prof.path}: {prof.shape} targets, fx {prof.fx_px:.1f} px, persistence {rho}, "
        f"acquisition {prof.acquisition_frames} frames"
    )
    print(f"{'class':<12}{'background':<11}{'R(0.5) m':>10}{'R(0.9) m':>10}{'false/h':>9}  measured (95 %)")
    for cls in prof.classes:
        for bg in BACKGROUNDS:
            m = (prof.false_tracks_measured or {}).get(bg)
            measured = (
                (
                    f"  {m.onsets} in {m.exposure_h:.3f} h ({m.frames} frames): "
                    f"[{m.low_per_hour:.2f}, {m.high_per_hour:.2f}]"
                )
                if m
                else "  not measured"
            )
            print(
                f"{cls.name:<12}{bg:<11}{prof.range_at(cls, bg, 0.5):>10.0f}{prof.range_at(cls, bg, 0.9):>10.0f}"
                f"{prof.false_tracks_per_hour[bg]:>9.2f}{measured}"
            )
    return 0


def _compare(args) -> int:
    # lazy, off `saa --help` (import cost, -X importtime: scenario ~0.1 s; engine ~2 s)
    from study.encounter.scenario import load_scenario
    from study.encounter.sensor_compare import compare, summary

    if args.encounters < 1:
        print(f"saa sensor compare: --encounters must be >= 1, got {args.encounters}", file=sys.stderr)
        return 2
    try:
        base = load_scenario(args.scenario)
        sensor = dataclasses.replace(base.sensor, profile=args.profile, background=args.background)
    except ValueError as exc:
        print(f"saa sensor compare: {exc}", file=sys.stderr)
        return 2

    dynamics = FlightModel(args.dynamics) if args.dynamics else base.dynamics
    base = dataclasses.replace(base, sensor=sensor, dynamics=dynamics)

    def progress(message, pair) -> None:
        print(message, flush=True)
        if args.json:  # one JSON line per encounter, written as it is flown
            with open(args.json, "a") as fh:
                fh.write(json.dumps(dataclasses.asdict(pair)) + "\n")

    from study.identity import scenario_inputs
    from study.outputs import OutputError, plan_outputs

    try:
        plan_outputs(scenario_inputs(base), {"--json": args.json})  # appended to: never over an input
    except OutputError as exc:
        print(f"saa sensor compare: {exc}", file=sys.stderr)
        return 2
    pairs = compare(base, args.encounters, args.seed, progress=progress)
    print(summary(pairs))
    return 0
