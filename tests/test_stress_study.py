"""The stress study: verdict rules on known counts, the shipped study file, and its reduced form end to end."""

import math
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest

from study.mc.stress import REFERENCE, TWIN, Axis, axes_of, stored_axes, thresholds, verdict_table, verdicts
from study.mc.studyfile import load_study

STRESS = Path(__file__).resolve().parent.parent / "study" / "studies" / "stress.toml"


def _runs(arm_id, name, nmac_flags, saa_enabled=True):
    return [
        {
            "arm_id": arm_id,
            "arm_name": name,
            "encounter_index": i,
            "status": "ok",
            "threatening": True,
            "nmac": bool(f),
            "lowc": True,
            "maneuvered": saa_enabled,
            "min_separation_m": 10.0 if f else 200.0,
            "max_path_deviation_m": 0.0,
            "time_to_rejoin_s": float("nan"),
            "saa_enabled": saa_enabled,
        }
        for i, f in enumerate(nmac_flags)
    ]


def _frame(arms):
    return pd.DataFrame([row for a in arms for row in _runs(*a)])


N = 80
UNEQUIPPED = [True] * N  # every encounter a collision unequipped


def test_verdicts_on_known_counts():
    ref = [i < 8 for i in range(N)]  # 10 % NMAC: risk ratio 0.1
    df = _frame(
        [
            (0, "unequipped", UNEQUIPPED, False),
            (1, REFERENCE, ref),
            (2, "noise: 1 px", [i < 10 for i in range(N)]),  # 12.5 %: not significantly worse than 10 %
            (3, "noise: 5 px", [i < 40 for i in range(N)]),  # 50 %: worse than the reference, better than unequipped
            (4, "noise: 9 px", [True] * N),  # 100 %: no benefit
        ]
    )
    axes = {f"noise: {n} px": Axis("noise", float(n)) for n in (1, 5, 9)}
    table = verdict_table(verdicts(df, axes)).set_index("arm")
    assert table.loc[REFERENCE, "verdict"] == "holds"
    assert table.loc["noise: 1 px", "verdict"] == "holds"
    assert table.loc["noise: 5 px", "verdict"] == "degrades"
    assert table.loc["noise: 9 px", "verdict"] == "breaks"
    assert table.loc["noise: 5 px", "rr_unequipped"] == pytest.approx(0.5)
    assert table.loc["noise: 5 px", "rr_reference"] == pytest.approx(5.0)  # 40 / 8, paired
    assert table.loc["noise: 5 px", "value"] == "5 px" and table.loc["noise: 5 px", "value_number"] == 5.0
    assert thresholds(verdicts(df, axes)) == {}  # "noise" has no reference value: no axis


def test_changed_world_is_compared_with_its_own_unequipped_twin():
    df = _frame(
        [
            (0, "unequipped", UNEQUIPPED, False),
            (1, REFERENCE, [i < 8 for i in range(N)]),
            (2, "intruder: turning", [i < 5 for i in range(N)]),
            (3, f"intruder: turning{TWIN}", [i < 10 for i in range(N)], False),  # only 10 collisions in that world
            (4, "intruder: gone", [False] * N),
            (5, f"intruder: gone{TWIN}", [False] * N, False),
        ]
    )
    axes = {"intruder: turning": Axis("intruder", "turning"), "intruder: gone": Axis("intruder", "gone")}
    table = verdict_table(verdicts(df, axes)).set_index("arm")
    assert table.loc["intruder: turning", "rr_unequipped"] == pytest.approx(0.5)  # 5 / 10, not 5 / 80
    assert table.loc["intruder: gone", "verdict"] == "n/a"
    assert f"intruder: turning{TWIN}" not in table.index  # twins are baselines, not verdicts


def test_thresholds_start_from_the_paper_value():
    df = _frame(
        [
            (0, "unequipped", UNEQUIPPED, False),
            (1, REFERENCE, [i < 8 for i in range(N)]),
            (2, "latency: 0.2 s", [i < 9 for i in range(N)]),
            (3, "latency: 0.5 s", [True] * N),
        ]
    )
    axes = {"latency: 0.2 s": Axis("latency", 0.2), "latency: 0.5 s": Axis("latency", 0.5)}
    assert thresholds(verdicts(df, axes)) == {"latency": "holds at 0.2 s -> breaks at 0.5 s"}


def test_the_axis_is_read_from_the_arm_not_from_its_name():
    df = _frame(
        [
            (0, "unequipped", UNEQUIPPED, False),
            (1, REFERENCE, [i < 8 for i in range(N)]),
            (2, "slow camera", [i < 40 for i in range(N)]),
        ]
    )
    (paper, slow) = verdicts(df, {"slow camera": Axis("frame rate", 5.0)})
    assert (slow.dimension, slow.value, slow.value_number) == ("frame rate", "slow camera", 5.0)
    assert (paper.dimension, paper.value) == (REFERENCE, REFERENCE) and math.isnan(paper.value_number)


def test_shipped_stress_study_has_every_dimension_and_twins():
    study = load_study(STRESS)
    names = [a["name"] for a in study.arms]
    assert REFERENCE in names and names[0] == "unequipped"
    axes = axes_of(study.arms)
    dimensions = {axis.dimension for axis in axes.values()}
    for needed in (
        "turn",
        "speed",
        "range",
        "pixel noise",
        "detection range",
        "false alarms",
        "dropouts",
        "latency",
        "frame rate",
        "lens",
        "intruder",
        "atmosphere",
        "baseline",
    ):
        assert needed in dimensions, needed
    for arm in study.arms:
        stressed = arm["saa_enabled"] and arm["name"] not in ("unequipped", REFERENCE)
        assert ("dimension" in arm) == stressed, arm["name"]
        if stressed:  # the label agrees with the explicit axis
            assert arm["name"].startswith(f"{arm['dimension']}: "), arm["name"]
            value = arm["value"]
            assert isinstance(value, str) or f"{value:g}" in arm["name"], arm["name"]
        if arm["name"].startswith(("intruder:", "atmosphere:")) and arm["saa_enabled"]:
            twin = next(a for a in study.arms if a["name"] == arm["name"] + TWIN)
            assert not twin["saa_enabled"] and twin["overrides"] == arm["overrides"]


def _fly_and_report(tmp_path, study_path: Path) -> None:
    """2 encounters x every arm of the study through the real runner, then the stress report: one verdict page, one
    page per dimension, the host-speed page and the violations page."""
    out = tmp_path / "stress.sqlite"
    run = [
        sys.executable,
        "-m",
        "study.cli",
        "mc",
        str(study_path),
        "--out",
        str(out),
        "--encounters",
        "2",
        "--workers",
        "2",
        "--no-progress",
    ]
    subprocess.run(run, check=True, capture_output=True, text=True, timeout=600)
    pdf = tmp_path / "stress.pdf"
    report = [sys.executable, "-m", "study.cli", "report", str(out), "-o", str(pdf), "--stress", "--worst", "0"]
    subprocess.run(report, check=True, capture_output=True, text=True, timeout=600)
    pages = pdf.read_bytes().count(b"/Type /Page") - pdf.read_bytes().count(b"/Type /Pages")
    dimensions = {axis.dimension for axis in stored_axes(out).values()}
    assert dimensions == {axis.dimension for axis in axes_of(load_study(study_path).arms).values()}
    assert pages == 1 + len(dimensions) + 2  # verdicts, one per dimension, host speed, violations


# The reduced form run by default: the reference, a numeric axis, a kind, a dimension of two kinds (the detector:
# near-ideal, and the profile fitted on faithful silhouettes), and a changed world with its twin.
REDUCED_ARMS = (
    "paper",
    "turn: bank",
    "latency: 0.2 s",
    "latency: 0.5 s",
    "detector: near-ideal",
    "detector: faithful silhouette",
    "atmosphere: crosswind 8 m/s",
    f"atmosphere: crosswind 8 m/s{TWIN}",
)


def test_reduced_stress_study_runs_and_reports(tmp_path):
    head, *arms = STRESS.read_text().split("\n[[arm]]")
    kept = [a for a in arms if any(f'name = "{name}"' in a for name in REDUCED_ARMS)]
    assert len(kept) == len(REDUCED_ARMS)
    reduced = tmp_path / "stress-reduced.toml"
    reduced.write_text(head + "".join(f"\n[[arm]]{a}" for a in kept))
    _fly_and_report(tmp_path, reduced)


@pytest.mark.slow
def test_full_stress_study_runs_and_reports(tmp_path):
    """CI's long form: 2 encounters x all 40 arms (about 2.5 minutes on 2 cores)."""
    _fly_and_report(tmp_path, STRESS)
