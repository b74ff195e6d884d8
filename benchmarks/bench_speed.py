"""This tree against the tagged baseline (``perf-baseline``, issue #12), measured side by side in CPU time.

    .venv/bin/python benchmarks/bench_speed.py [--repeats 5] [--study-encounters 6] [--machinery-runs 1200]

The baseline is extracted with ``git archive`` into a temporary directory; one measurement process runs in each
tree (``benchmarks/speed_probe.py``, the same file for both) and the two are asked in turn, the order alternating
every repeat (ABBA), so both see the same share of this shared machine. Times are CPU seconds of the measuring thread
(``time.thread_time``), or of the whole main process for the study machinery (``time.process_time``): wall-clock
on a shared 2-core machine swings 3-12x, CPU time by a few percent. Every ratio is printed as the ratio of the minima
(the least disturbed repeat of each) and the median of the per-repeat ratios.

Targets (issue #12):
  1. closed loop / bare JSBSim, same two aircraft and sim time: <= 2.0 (stretch 1.5)
  2. example study runs per CPU-second, this tree / baseline: >= 1.8 (both fly the baseline's example.toml: the
     same encounters and arms; the current example names options the baseline cannot read)
  3. study machinery with a no-op flight function, 64 worker threads: main-process CPU per run < 1 ms; worker
     RSS growth < 10 MiB over 1000 runs
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tarfile
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PROBE = Path(__file__).resolve().with_name("speed_probe.py")
# The code issue #12 measured (main before the speed work; tagged perf-baseline where tags were kept). The
# commit, not the tag, so a clone without tags still finds it.
BASELINE_TAG = "eba32b9be3d5"
TARGET_RATIO, STRETCH_RATIO, TARGET_STUDY, TARGET_MAIN_MS, TARGET_RSS_MIB = 2.0, 1.5, 1.8, 1.0, 10.0


def extract_baseline(tag: str, dest: Path) -> Path:
    archive = subprocess.run(["git", "-C", str(ROOT), "archive", tag], check=True, capture_output=True).stdout
    tar_path = dest / "baseline.tar"
    tar_path.write_bytes(archive)
    with tarfile.open(tar_path) as tar:
        tar.extractall(dest / "tree", filter="data")
    return dest / "tree"


class Probe:
    """A ``speed_probe.py`` process importing from ``tree``."""

    def __init__(self, label: str, tree: Path) -> None:
        self.label = label
        env = dict(os.environ, PYTHONPATH=f"{tree}{os.pathsep}{PROBE.parent}", MPLBACKEND="Agg")
        self.proc = subprocess.Popen(
            [sys.executable, str(PROBE)], cwd=tree, env=env, text=True, stdin=subprocess.PIPE, stdout=subprocess.PIPE
        )

    def ask(self, what: str, **kwargs) -> dict:
        self.proc.stdin.write(json.dumps({"what": what, **kwargs}) + "\n")
        self.proc.stdin.flush()
        for line in self.proc.stdout:
            if line.startswith("@@"):
                return json.loads(line[2:])
        raise SystemExit(f"{self.label} probe died (exit {self.proc.wait()})")

    def close(self) -> None:
        self.proc.stdin.close()
        self.proc.wait(timeout=60)


def interleaved(probes: list[Probe], repeats: int, what: str, **kwargs) -> dict[str, list[dict]]:
    out: dict[str, list[dict]] = {p.label: [] for p in probes}
    for i in range(repeats):
        for p in probes if i % 2 == 0 else probes[::-1]:
            out[p.label].append(p.ask(what, **kwargs))
    return out


def ratios(num: list[float], den: list[float]) -> tuple[float, float]:
    """(ratio of the minima, median of the per-repeat ratios)."""
    return min(num) / min(den), statistics.median(n / d for n, d in zip(num, den, strict=True))


def verdict(value: float, goal: float, below: bool = True) -> str:
    return "met" if (value <= goal if below else value >= goal) else "MISSED"


def closed_loop(probes: list[Probe], scenario: str, repeats: int) -> None:
    # each closed loop right beside its own bare stepping (ABBA over the trees), so that a change in the machine's
    # load between rounds does not land on one side of a ratio
    closed: dict[str, list[dict]] = {p.label: [] for p in probes}
    bare: dict[str, list[dict]] = {p.label: [] for p in probes}
    for i in range(repeats):
        for p in probes if i % 2 == 0 else probes[::-1]:
            closed[p.label].append(p.ask("closed", scenario=scenario))
            bare[p.label].append(p.ask("bare", scenario=scenario))
    steps = {p.label: bare[p.label][0]["steps"] // 2 for p in probes}  # each tree's own copy of the scenario
    print(
        f"1. closed loop vs bare JSBSim: {scenario}, SAA on, 2 x {steps['current']} JSBSim steps (the baseline's "
        f"scenario: 2 x {steps['baseline']}); thread CPU ms, {repeats} interleaved repeats"
    )
    print(f"   {'tree':<9} {'closed min':>10} {'median':>8} {'bare min':>9} {'median':>8}   ratio min / median")
    cpu = {}
    for p in probes:
        c = [r["cpu_s"] for r in closed[p.label]]
        b = [r["cpu_s"] for r in bare[p.label]]
        cpu[p.label] = c
        r_min, r_med = ratios(c, b)
        note = (
            (
                f"   target <= {TARGET_RATIO}: {verdict(r_med, TARGET_RATIO)}, stretch <= {STRETCH_RATIO}: "
                f"{verdict(r_med, STRETCH_RATIO)}"
            )
            if p.label == "current"
            else ""
        )
        print(
            f"   {p.label:<9} {min(c) * 1e3:10.1f} {statistics.median(c) * 1e3:8.1f} {min(b) * 1e3:9.1f} "
            f"{statistics.median(b) * 1e3:8.1f}   {r_min:5.2f} / {r_med:5.2f}{note}"
        )
    s_min, s_med = ratios(cpu["baseline"], cpu["current"])
    print(
        f"   closed-loop speed-up, baseline CPU / current CPU: {s_min:.2f} / {s_med:.2f} (each tree flies its own "
        "copy of the scenario)"
    )
    # A Monte Carlo run logs only what its metrics read (run_encounter(metrics_only=True)); the baseline has no
    # such log, so this row is the current tree's only, against its own bare stepping of the same repeats.
    current = probes[1]
    lean, lean_bare = [], []
    for _ in range(repeats):  # interleaved with its own bare stepping
        lean.append(current.ask("closed", scenario=scenario, metrics_only=True))
        lean_bare.append(current.ask("bare", scenario=scenario))
    if all(r["supported"] for r in lean):
        c = [r["cpu_s"] for r in lean]
        b = [r["cpu_s"] for r in lean_bare]
        r_min, r_med = ratios(c, b)
        print(
            f"   {'current, metrics-only log (a Monte Carlo run)':<46} closed min {min(c) * 1e3:.1f}, median "
            f"{statistics.median(c) * 1e3:.1f}   ratio min / median {r_min:5.2f} / {r_med:5.2f}"
        )


def study_throughput(probes: list[Probe], study: str, n_enc: int, repeats: int) -> None:
    runs = interleaved(probes, repeats, "study_runs", path=study, indices=list(range(n_enc)))
    per_pass = {label: [sum(r["cpu_s"] for r in rep["runs"]) for rep in reps] for label, reps in runs.items()}
    n = len(runs["current"][0]["runs"])
    print(
        f"\n2. example study mix: {study}, encounters 0-{n_enc - 1} x every arm = {n} runs per pass, "
        f"{repeats} interleaved passes; thread CPU"
    )
    for label, totals in per_pass.items():
        print(
            f"   {label:<9} runs per CPU-second: best pass {n / min(totals):6.2f}, median pass "
            f"{n / statistics.median(totals):6.2f}  ({1e3 * min(totals) / n:.0f} ms CPU per run)"
        )
    s_min, s_med = ratios(per_pass["baseline"], per_pass["current"])
    print(
        f"   runs per CPU-second, current / baseline: {s_min:.2f} / {s_med:.2f}   target >= {TARGET_STUDY}: "
        f"{verdict(s_med, TARGET_STUDY, below=False)}"
    )
    tags = {label: [(r["index"], r["arm"], r["tag"]) for r in reps[0]["runs"]] for label, reps in runs.items()}
    moved = [(a, b) for a, b in zip(tags["baseline"], tags["current"], strict=True) if a != b]
    print(
        f"   discrete outcome (outcome:nmac:lowc:switches) per run: {n - len(moved)} of {n} identical"
        + "".join(f"\n     encounter {a[0]} arm {a[1]}: {a[2]} -> {b[2]}" for a, b in moved)
    )


def machinery(probes: list[Probe], study: str, n_runs: int, processes: int, threads: int, repeats: int) -> None:
    res = interleaved(
        probes,
        repeats,
        "machinery",
        path=study,
        n_runs=n_runs,
        worker_processes=processes,
        threads=threads,
        flight="noop_flight:fly",
    )
    print(
        f"\n3. study machinery: {n_runs} runs of a no-op flight function, local cluster of {processes} worker "
        f"processes x {threads} threads = {processes * threads} workers; CPU of the main process (client, "
        f"scheduler, store), {repeats} interleaved repeats"
    )
    for label, reps in res.items():
        per_run = [r["cpu_s"] / r["runs"] * 1e3 for r in reps]
        rate = [r["runs"] / r["wall_s"] for r in reps]
        growth = [g for r in reps for g in r["worker_rss_growth_mib"]]
        main_growth = [r["main_rss_growth_mib"] for r in reps]
        note = (
            f"   target < {TARGET_MAIN_MS} ms: {verdict(statistics.median(per_run), TARGET_MAIN_MS)}"
            if label == "current"
            else ""
        )
        print(
            f"   {label:<9} main CPU per run: min {min(per_run):.2f} ms, median {statistics.median(per_run):.2f} "
            f"ms (ceiling {1e3 / statistics.median(per_run):.0f} runs/s; reached {max(rate):.0f} runs/s here)"
            f"{note}"
        )
        print(
            f"   {'':<9} RSS growth over {n_runs} runs: workers max {max(growth):.1f} MiB (target < "
            f"{TARGET_RSS_MIB * n_runs / 1000:.0f}), main process median {statistics.median(main_growth):.1f} MiB"
        )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--baseline", default=BASELINE_TAG, help="git tag or commit to compare with")
    ap.add_argument("--scenario", default="paper-1-head-on")
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument(
        "--study",
        default=None,
        help="study file both trees fly (default: the baseline's study/studies/example.toml, which both "
        "trees read; this tree's own example uses options the baseline does not know)",
    )
    ap.add_argument("--study-encounters", type=int, default=6)
    ap.add_argument("--study-repeats", type=int, default=3)
    ap.add_argument("--machinery-runs", type=int, default=1200)
    ap.add_argument("--machinery-repeats", type=int, default=2)
    ap.add_argument("--worker-processes", type=int, default=4)
    ap.add_argument("--threads", type=int, default=16)
    ap.add_argument("--only", choices=("closed", "study", "machinery"), action="append")
    args = ap.parse_args()
    only = set(args.only or ("closed", "study", "machinery"))
    with tempfile.TemporaryDirectory() as tmp:
        base = extract_baseline(args.baseline, Path(tmp))
        study = args.study or str(base / "study" / "studies" / "example.toml")
        probes = [Probe("baseline", base), Probe("current", ROOT)]
        try:
            print(f"baseline {args.baseline} ({base}) against {ROOT}")
            for p in probes:  # warm-up: imports, model files in the page cache
                p.ask("closed", scenario=args.scenario)
            if "closed" in only:
                closed_loop(probes, args.scenario, args.repeats)
            if "study" in only:
                study_throughput(probes, study, args.study_encounters, args.study_repeats)
            if "machinery" in only:
                machinery(
                    probes, study, args.machinery_runs, args.worker_processes, args.threads, args.machinery_repeats
                )
        finally:
            for p in probes:
                p.close()


if __name__ == "__main__":
    main()
