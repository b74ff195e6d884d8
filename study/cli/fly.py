"""``saa fly``: fly one trimmed JSBSim aircraft straight and level (or through a rate step) and summarise."""

from __future__ import annotations

import math
import sys

MODELS = {"host": "host_uav", "c172p": "c172p"}
DEFAULT_AIRSPEED_M_S = {"host": 20.0, "c172p": 50.0}


def register(sub) -> None:
    p = sub.add_parser("fly", help="fly a trimmed JSBSim aircraft and print a summary of the flight")
    p.add_argument("--aircraft", choices=sorted(MODELS), default="host")
    p.add_argument("--seconds", type=float, default=60.0, help="flight time, s")
    p.add_argument("--turn-mode", choices=("skid", "bank"), default="skid", help="host only")
    p.add_argument("--airspeed", type=float, default=None, help="trim airspeed, m/s (host 20: the paper's; c172p 50)")
    p.add_argument(
        "--altitude",
        type=float,
        default=500.0,
        help="altitude above the local origin, m (the origin is 1000 m above sea level)",
    )
    p.add_argument("--heading-deg", type=float, default=0.0)
    p.add_argument("--no-airspeed-hold", action="store_true", help="host: throttle fixed at trim")
    p.add_argument("--step", choices=("none", "pitch", "yaw"), default="none", help="host: rate step command")
    p.add_argument("--step-rate", type=float, default=0.1, help="step size, rad/s")
    p.add_argument("--step-at", type=float, default=5.0, help="step start, s")
    p.add_argument("--step-duration", type=float, default=3.0, help="step length, s (then back to zero)")
    p.set_defaults(func=_run)


def _run(args) -> int:
    from study.errors import AircraftDiverged, SAAStudyError
    from study.world.flight.aircraft import JSBSimAircraft
    from study.world.flight.autopilot import TurnMode
    from study.world.flight.geodesy import GeodeticOrigin
    from study.world.flight.trim_envelope import check_trimmable
    from study.world.flight.vehicle import AircraftInit

    refused = _refused_flag(args)
    if refused:
        print(refused, file=sys.stderr)
        return 2
    model = MODELS[args.aircraft]
    airspeed = args.airspeed if args.airspeed is not None else DEFAULT_AIRSPEED_M_S[args.aircraft]
    heading = math.radians(args.heading_deg)
    init = AircraftInit(model, (0.0, 0.0, -args.altitude), heading, 0.0, airspeed)
    # the envelope is tabled above sea level; this command flies above GeodeticOrigin's default height
    origin_height_m = GeodeticOrigin().height_m
    above_sea_m = origin_height_m + args.altitude
    try:
        check_trimmable(model, (airspeed, airspeed), (above_sea_m, above_sea_m), "saa fly", "--airspeed")
    except ValueError as exc:
        print(exc, file=sys.stderr)
        return 2
    ac = JSBSimAircraft(model)
    try:
        ac.reset(init, turn_mode=TurnMode[args.turn_mode.upper()], airspeed_hold=not args.no_airspeed_hold)
    except AircraftDiverged:  # JSBSim's trim did not converge (inside the tabled envelope, or above its top)
        print(_trim_failed(model, airspeed, args.altitude, origin_height_m), file=sys.stderr)
        return 2
    try:
        states = _fly(ac, args, heading, airspeed)
    except SAAStudyError as err:
        from study.cli import one_line

        print(f"saa fly: {one_line(err)}", file=sys.stderr)
        return 1
    _print_summary(ac, args, states, heading, airspeed)
    return 0


def _refused_flag(args) -> str:
    """The message for the first flag out of its range, or ""."""
    for flag, value, low in (
        ("--seconds", args.seconds, 0.1),
        ("--step-rate", abs(args.step_rate), 0.0),
        ("--step-at", args.step_at, 0.0),
        ("--step-duration", args.step_duration, 0.0),
        ("--altitude", args.altitude, 30.0),
    ):
        if not (math.isfinite(value) and value >= low):
            return f"saa fly: {flag} = {value:g}: allowed a finite number >= {low:g}"
    return ""


def _fly(ac, args, heading_rad: float, airspeed_m_s: float) -> list:
    """The states of 0.1 s frames over ``--seconds``: the rate step on a model with the rate autopilot, else its
    line hold."""
    if ac.autopilot is None:
        ac.hold_line(heading_rad, args.altitude, airspeed_m_s)
    states = []
    dt = 0.1
    for k in range(round(args.seconds / dt)):
        t = k * dt
        if ac.autopilot is not None:
            on = args.step != "none" and args.step_at <= t < args.step_at + args.step_duration
            q = args.step_rate if on and args.step == "pitch" else 0.0
            r = args.step_rate if on and args.step == "yaw" else 0.0
            ac.command_rates(q, r)
        states.append(ac.advance(dt))
    return states


def _print_summary(ac, args, log: list, heading: float, airspeed: float) -> None:
    import numpy as np

    trim = ac.trim
    alt = np.array([s.altitude_m for s in log])
    spd = np.array([s.airspeed_m_s for s in log])
    hdg = np.array([math.remainder(s.yaw_rad - heading, 2 * math.pi) for s in log])
    roll = np.array([s.roll_rad for s in log])
    beta = np.array([s.beta_rad for s in log])
    last = log[-1]
    print(f"aircraft {ac.model}  mode {args.turn_mode}  airspeed hold {'off' if args.no_airspeed_hold else 'on'}  "
          f"step {args.step}")  # fmt: skip
    print(f"load {ac.load_time_s * 1e3:.1f} ms, reset+trim {ac.reset_time_s * 1e3:.1f} ms")
    print(
        f"trim: alpha {math.degrees(trim.alpha_rad):.2f} deg, pitch {math.degrees(trim.pitch_rad):.2f} deg, "
        f"throttle {trim.throttle_norm:.3f}, elevator {trim.elevator_norm:+.3f} (pitch trim "
        f"{trim.pitch_trim_norm:+.3f}), aileron {trim.aileron_norm:+.3f}, rudder {trim.rudder_norm:+.3f}"
    )
    print(f"excursions over {args.seconds:.0f} s: altitude {alt.min() - args.altitude:+.2f} / "
          f"{alt.max() - args.altitude:+.2f} m, airspeed {spd.min() - airspeed:+.2f} / {spd.max() - airspeed:+.2f} "
          f"m/s, heading {math.degrees(hdg.min()):+.2f} / {math.degrees(hdg.max()):+.2f} deg, "
          f"|roll| max {math.degrees(np.abs(roll).max()):.2f} deg, |beta| max "
          f"{math.degrees(np.abs(beta).max()):.2f} deg")  # fmt: skip
    n, e, d = last.position_ned_m
    heading_deg = math.degrees(math.remainder(last.yaw_rad, 2 * math.pi))
    print(f"final t {last.t_s:.1f} s: NED ({n:.1f}, {e:.1f}, {d:.1f}) m, airspeed {last.airspeed_m_s:.2f} m/s, "
          f"heading {heading_deg:.2f} deg, roll {math.degrees(last.roll_rad):.2f} deg, "
          f"pitch {math.degrees(last.pitch_rad):.2f} deg, alpha {math.degrees(last.alpha_rad):.2f} deg")  # fmt: skip


def _trim_failed(model: str, airspeed_m_s: float, altitude_m: float, origin_height_m: float) -> str:
    """One line for a trim that failed: the aircraft, speed and altitude, and what to change."""
    from study.world.flight.trim_envelope import envelopes, trimmable_range

    above_sea_m = origin_height_m + altitude_m
    top_m = max(envelopes()[model]["altitudes_m"])
    lo, hi = trimmable_range(model, above_sea_m, above_sea_m)
    if above_sea_m > top_m:
        change = (
            f"its trim envelope is measured up to {top_m:g} m above sea level (aircraft/trim-envelopes.toml); "
            f"choose --altitude <= {top_m - origin_height_m:g}"
        )
    else:
        change = (
            f"choose --airspeed in {lo:g} .. {hi:g} m/s (aircraft/trim-envelopes.toml), a lower --altitude or "
            "another --aircraft"
        )
    return (
        f"saa fly: aircraft {model!r} does not trim level at --airspeed {airspeed_m_s:g} m/s, --altitude "
        f"{altitude_m:g} m ({above_sea_m:g} m above sea level); {change}"
    )
