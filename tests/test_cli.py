import subprocess
import sys
from pathlib import Path

from study.cli import COMMANDS, build_parser


def test_every_subcommand_is_registered():
    parser = build_parser()
    text = parser.format_help()
    for name in COMMANDS:
        assert name.replace("_", "-") in text


def test_saa_help_runs_as_a_program():
    out = subprocess.run([sys.executable, "-m", "study.cli", "--help"], capture_output=True, text=True, check=True)
    assert "usage: saa" in out.stdout


def test_saa_fly_reports_a_failed_trim_in_one_line():
    """20 km passes the envelope check (above its top row that row's speeds apply), but JSBSim cannot trim there:
    the user sees one line naming the aircraft, speed and altitude and what to change, and a non-zero exit."""
    from study.world.flight.trim_envelope import envelopes

    cmd = [sys.executable, "-m", "study.cli", "fly", "--altitude", "20000", "--airspeed", "30", "--seconds", "1"]
    run = subprocess.run(cmd, capture_output=True, text=True, cwd=Path(__file__).resolve().parents[1])
    assert run.returncode == 2 and run.stdout == "" and len(run.stderr.strip().splitlines()) == 1, run.stderr
    top_m = max(envelopes()["host_uav"]["altitudes_m"])
    origin_m = 1000.0  # the command's origin height (its --altitude help)
    for part in (
        "'host_uav'",
        "--airspeed 30 m/s",
        "--altitude 20000 m",
        f"{20000 + origin_m:g} m above sea level",
        f"choose --altitude <= {top_m - origin_m:g}",
    ):
        assert part in run.stderr, (part, run.stderr)
