"""``saa mc --until-halfwidth``: batches of encounters until the named arms' risk ratios are narrow enough."""

import math

import numpy as np
import pytest

from study.cli import main
from study.mc.stats import paired_risk_ratio
from study.mc.store import iter_runs
from study.mc.studyfile import load_study
from study.mc.until import relative_halfwidth, run_until
from tests.test_mc_flights import LEVEL_STUDY, fake_fly

ARMS = """
[[arm]]
name = "half"
overrides = {"saa.r0_rad" = 0.08}
[[arm]]
name = "most"
overrides = {"saa.r0_rad" = 0.12}
"""
N = 60  # encounters in the study (the cap)
BATCH = 10
FLIGHT = "tests.test_mc_until:coin_fly"


def coin_fly(record, arm, seed):
    """NMAC by a coin of the encounter's seed (p 0.5, paired across arms); arm 1 keeps half of them, arm 2 90 %."""
    u_ref, u_arm = np.random.default_rng(seed).uniform(size=2)
    keep = (1.0, 0.5, 0.9)[arm["arm_id"]]
    return {**fake_fly(record, arm, seed), "nmac": bool(u_ref < 0.5 and u_arm < keep)}


@pytest.fixture(scope="module")
def client():
    from distributed import Client, LocalCluster

    with (
        LocalCluster(
            n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address=":0"
        ) as cluster,
        Client(cluster) as c,
    ):
        yield c


@pytest.fixture(scope="module")
def study_path(tmp_path_factory):
    path = tmp_path_factory.mktemp("until") / "s.toml"
    path.write_text(LEVEL_STUDY.replace("encounters = 10", f"encounters = {N}") + ARMS)
    return path


def widths(out, encounters):
    """Each equipped arm's relative half-width on the stored rows of the first ``encounters``, computed here from
    the rows with the paired score interval (not through the summary the tool uses)."""
    rows = [r for r in iter_runs(out) if r["encounter_index"] < encounters and r["threatening"]]
    ref = {r["encounter_index"]: bool(r["nmac"]) for r in rows if r["arm_id"] == 0}
    out_w = {}
    for arm_id in (1, 2):
        arm = {r["encounter_index"]: bool(r["nmac"]) for r in rows if r["arm_id"] == arm_id}
        common = sorted(set(arm) & set(ref))
        rr = paired_risk_ratio([arm[i] for i in common], [ref[i] for i in common])
        out_w[arm_id] = relative_halfwidth(rr.ratio, rr.lo, rr.hi)
    return out_w


def content(out):
    return sorted((r["encounter_index"], r["arm_id"], r["nmac"], r["seed"]) for r in iter_runs(out))


@pytest.fixture(scope="module")
def full(study_path, client, tmp_path_factory):
    """The whole study flown in batches with an unreachable half-width (it stops at the cap)."""
    out = tmp_path_factory.mktemp("full") / "full.sqlite"
    res = run_until(
        load_study(study_path), out, halfwidth=1e-6, batch=BATCH, client=client, progress=False, flight=FLIGHT
    )
    return out, res


def test_stops_at_the_cap_when_never_narrow(full):
    out, res = full
    assert [b.encounters for b in res.batches] == list(range(BATCH, N + 1, BATCH))
    assert "cap (60)" in res.reason
    assert (res.run.total, res.run.ok, res.run.failed) == (3 * N, 3 * N, 0)
    assert len(content(out)) == 3 * N
    for b in res.batches:  # each batch's printed widths are the independent ones on its rows
        w = widths(out, b.encounters)
        assert [a.relative_halfwidth for a in b.arms] == pytest.approx([w[1], w[2]], rel=1e-9)


def expected_stop(out, h, arms=(1, 2)):
    for n in range(BATCH, N + 1, BATCH):
        if all(widths(out, n)[a] <= h for a in arms):
            return n
    return None


def test_stops_at_the_first_batch_whose_intervals_are_narrow(full, study_path, client, tmp_path):
    out_full, _ = full
    h = max(widths(out_full, 3 * BATCH).values())  # narrow at 30 encounters, and (checked) not before
    stop = expected_stop(out_full, h)
    assert stop is not None and BATCH < stop < N
    out = tmp_path / "r.sqlite"
    res = run_until(load_study(study_path), out, halfwidth=h, batch=BATCH, client=client, progress=False, flight=FLIGHT)
    assert res.batches[-1].encounters == stop and len(res.batches) == stop // BATCH
    assert "after 30 encounters" in res.reason or f"after {stop} encounters" in res.reason
    assert content(out) == [c for c in content(out_full) if c[0] < stop]  # exactly the first `stop` encounters


def test_only_the_named_arm_decides(full, study_path, client, tmp_path):
    out_full, _ = full
    h = widths(out_full, 2 * BATCH)[1]
    stop = expected_stop(out_full, h, arms=(1,))
    out = tmp_path / "r.sqlite"
    res = run_until(
        load_study(study_path),
        out,
        halfwidth=h,
        arms=["half"],
        batch=BATCH,
        client=client,
        progress=False,
        flight=FLIGHT,
    )
    assert [a.arm for a in res.batches[-1].arms] == ["half"]
    assert res.batches[-1].encounters == stop


def test_resume_continues_the_batches_without_lost_or_duplicated_rows(full, study_path, client, tmp_path):
    out_full, _ = full
    h = max(widths(out_full, 4 * BATCH).values())
    stop = expected_stop(out_full, h)
    out = tmp_path / "r.sqlite"
    study = load_study(study_path)
    first = run_until(
        study, out, halfwidth=h, batch=BATCH, max_encounters=15, client=client, progress=False, flight=FLIGHT
    )
    assert [b.encounters for b in first.batches] == [10, 15] and "cap (15)" in first.reason
    res = run_until(study, out, halfwidth=h, batch=BATCH, resume=True, client=client, progress=False, flight=FLIGHT)
    assert res.run.skipped == 3 * 15 and res.run.ok == 3 * (stop - 15)
    assert content(out) == [c for c in content(out_full) if c[0] < stop]


@pytest.mark.parametrize(
    "extra, message",
    [
        (["--until-halfwidth", "0"], "--until-halfwidth = 0.0: allowed"),
        (["--until-halfwidth", "1"], "--until-halfwidth = 1.0: allowed"),
        (["--until-halfwidth", "nan"], "--until-halfwidth = nan: allowed"),
        (["--until-halfwidth", "-0.1"], "--until-halfwidth = -0.1: allowed"),
        (["--until-halfwidth", "0.1", "--batch", "0"], "--batch = 0: allowed 1 or more"),
        (["--until-halfwidth", "0.1", "--halfwidth-arms", "half", "nope"], "--halfwidth-arms 'nope': not an equip"),
        (["--until-halfwidth", "0.1", "--halfwidth-arms", "unequipped"], "--halfwidth-arms 'unequipped': not an"),
        (["--batch", "5"], "--batch needs --until-halfwidth"),
        (["--halfwidth-arms", "half"], "--halfwidth-arms needs --until-halfwidth"),
    ],
)
def test_bad_input_is_one_line_and_exit_2_before_any_flight(study_path, tmp_path, capsys, extra, message):
    out = tmp_path / "r.sqlite"
    code = main(["mc", str(study_path), "--out", str(out), "--no-progress", "--flight", FLIGHT, *extra])
    err = capsys.readouterr().err
    assert code == 2 and len(err.strip().splitlines()) == 1 and message in err, err
    assert not out.exists()


def test_cli_prints_each_batch_and_why_it_stopped(study_path, tmp_path, capsys):
    out = tmp_path / "r.sqlite"
    argv = ["mc", str(study_path), "--out", str(out), "--no-progress", "--flight", FLIGHT, "--workers", "1"]
    code = main([*argv, "--encounters", "20", "--until-halfwidth", "0.01", "--batch", "10"])
    printed = capsys.readouterr().out
    assert code == 0, printed
    lines = [line for line in printed.splitlines() if " encounters: n " in line]
    assert [line.split()[0] for line in lines] == ["10", "20"]
    w = widths(out, 10)
    assert f"+-{w[1]:.1%}" in lines[0] and f"+-{w[2]:.1%}" in lines[0] and "failed 0" in lines[0]
    assert "stopped: the encounter cap (20)" in printed
    assert math.isfinite(w[1])
