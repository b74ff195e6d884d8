"""Cost of the rate autopilot on top of bare JSBSim stepping, and model load vs reset time.

    .venv/bin/python benchmarks/bench_autopilot.py

Bare: host_uav without its ``<system file="rate_autopilot"/>`` line (a temporary copy), stepped with
``fdm.run()``. Autopilot: the real host_uav (autopilot channels at execrate 2: 60 Hz) and a temporary
variant with the channels at every 120 Hz step, engaged, stepped with ``fdm.run()`` the same way. Interface:
the real host_uav through ``JSBSimAircraft`` with the autopilot engaged, commands written at 10 Hz,
divergence checks and a state per command -- everything a study run pays.
Goal: the autopilot and its command interface add under 25 % to bare stepping.
Timings are the best of interleaved repeats: the machine is shared and single runs vary by tens of percent.
"""

from __future__ import annotations

import math
import shutil
import tempfile
import time
from pathlib import Path

from study.world.flight import properties as P
from study.world.flight.aircraft import PROJECT_AIRCRAFT_DIR, JSBSimAircraft, load_fdm
from study.world.flight.vehicle import AircraftInit

SIM_S = 10.0
REPEATS = 21
INIT = AircraftInit("host_uav", (0.0, 0.0, -500.0), 0.0, 0.0, 25.0)


def model_variants(tmp: Path) -> Path:
    """host_uav_bare (no autopilot) and host_uav_ap120 (autopilot channels every step) under ``tmp``."""
    src = PROJECT_AIRCRAFT_DIR / "host_uav"
    text = (src / "host_uav.xml").read_text()
    line = '<system file="rate_autopilot"/>'
    if line not in text:
        raise SystemExit(f"host_uav.xml has no {line!r}; nothing to compare")
    text = text.replace('<system file="line_guidance"/>', "")  # guidance is not what this measures
    for name, xml in (("host_uav_bare", text.replace(line, "")), ("host_uav_ap120", text)):
        dst = tmp / name
        dst.mkdir()
        (dst / f"{name}.xml").write_text(xml)
        shutil.copytree(src / "Engines", dst / "Engines")
    systems = tmp / "host_uav_ap120" / "Systems"
    systems.mkdir()
    ap = (src / "Systems" / "rate_autopilot.xml").read_text()
    (systems / "rate_autopilot.xml").write_text(ap.replace(' execrate="2"', ""))
    return tmp


def bare_steps(fdm, n: int, engage: bool = False) -> float:
    """Seconds per ``fdm.run()`` from a near-trim initial condition (``engage``: switch the autopilot on)."""
    P.write(fdm, P.IC_H_SL, 1500.0)
    P.write(fdm, P.IC_VT, INIT.airspeed_m_s)
    fdm.run_ic()
    P.write(fdm, P.ENGINES_RUNNING, -1)
    P.write(fdm, P.THROTTLE_CMD, 0.2)
    P.write(fdm, P.ELEVATOR_CMD, -0.33)  # near host_uav's trim, so both runs fly similar states
    if engage:
        P.write(fdm, P.AP_ELEVATOR_TRIM, -0.33)
        P.write(fdm, P.AP_THROTTLE_TRIM, 0.2)
        P.write(fdm, P.AP_ENABLED, 1.0)
    run = fdm.run
    t0 = time.perf_counter()
    for _ in range(n):
        run()
    return (time.perf_counter() - t0) / n


def bare_wrapped_steps(ac: JSBSimAircraft, n: int) -> float:
    """Seconds per step of the bare model through ``JSBSimAircraft.advance`` at 10 Hz (state + checks, no
    commands: it has no autopilot). The same Python sampling a study pays with or without the autopilot."""
    bare_steps(ac.fdm, 1)  # placed by hand as in bare_steps, untrimmed
    t0 = time.perf_counter()
    for _ in range(round(n / ac.rate_hz * 10)):
        ac.advance(0.1)
    return (time.perf_counter() - t0) / n


def wrapped_steps(ac: JSBSimAircraft, n: int) -> float:
    """Seconds per step through ``JSBSimAircraft``: 10 Hz commands, divergence checks, a state per command."""
    ac.reset(INIT)
    t0 = time.perf_counter()
    for k in range(round(n / ac.rate_hz * 10)):
        ac.command_rates(0.02 * math.sin(0.05 * k), 0.02 * math.cos(0.03 * k))
        ac.advance(0.1)
    return (time.perf_counter() - t0) / n


def main() -> None:
    t0 = time.perf_counter()
    ac = JSBSimAircraft("host_uav")
    load_s = time.perf_counter() - t0
    resets = []
    for _ in range(20):
        ac.reset(INIT)
        resets.append(ac.reset_time_s)
    n = round(SIM_S * ac.rate_hz)
    bare = raw = raw120 = wrapped = bare_wrapped = math.inf
    with tempfile.TemporaryDirectory() as tmp:
        variants = model_variants(Path(tmp))
        fdm_bare = load_fdm("host_uav_bare", variants, ac.rate_hz)
        fdm_120 = load_fdm("host_uav_ap120", variants, ac.rate_hz)
        ac_bare = JSBSimAircraft("host_uav_bare", aircraft_dir=variants, rate_hz=ac.rate_hz)
        for _ in range(REPEATS):  # interleaved, best of each
            bare = min(bare, bare_steps(fdm_bare, n))
            raw = min(raw, bare_steps(ac.fdm, n, engage=True))  # same path as the variants; reset below
            raw120 = min(raw120, bare_steps(fdm_120, n, engage=True))
            wrapped = min(wrapped, wrapped_steps(ac, n))
            bare_wrapped = min(bare_wrapped, bare_wrapped_steps(ac_bare, n))
    print(f"host_uav at {ac.rate_hz:.0f} Hz, best of {REPEATS} interleaved x {SIM_S:.0f} s simulated, per JSBSim step")
    print(f"  bare JSBSim step (no autopilot system)          {bare * 1e6:7.2f} us")
    print(f"  + autopilot, channels at 120 Hz (variant)       {raw120 * 1e6:7.2f} us   ratio {raw120 / bare:.3f}")
    print(f"  + autopilot, channels at 60 Hz (shipped)        {raw * 1e6:7.2f} us   ratio {raw / bare:.3f}")
    print(f"  + JSBSimAircraft (10 Hz commands, state, checks) {wrapped * 1e6:6.2f} us   ratio {wrapped / bare:.3f}")
    print(f"  bare model through JSBSimAircraft (state, checks) {bare_wrapped * 1e6:5.2f} us")
    print(f"  autopilot alone (60 Hz) adds                    {100 * (raw / bare - 1):+7.1f} %   (goal < +25 %)")
    print(f"  autopilot + commands, both through the wrapper  {100 * (wrapped / bare_wrapped - 1):+7.1f} %")
    print(f"  autopilot + whole Python interface vs bare run  {100 * (wrapped / bare - 1):+7.1f} %")
    print(f"  real-time factor with the full interface        {1 / (wrapped * ac.rate_hz):7.0f} x")
    print(f"load (FGFDMExec + load_model + catalog check)     {load_s * 1e3:7.2f} ms")
    print(f"reset (ic + run_ic + trim), mean of 20            {1e3 * sum(resets) / len(resets):7.2f} ms "
          f"(min {1e3 * min(resets):.2f}, max {1e3 * max(resets):.2f})")  # fmt: skip


if __name__ == "__main__":
    main()
