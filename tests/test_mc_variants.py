"""The variants study's table (study.mc.variants) on hand-made paired outcomes with known counts."""

import pandas as pd

from study.mc.variants import table


def _runs():
    rows = []
    # 10 threatening encounters: unequipped NMAC on 0-7; fixed turn on 0-3; "v" on 0-1 and an induced one on 9.
    nmacs = {"unequipped": set(range(8)), "baseline: fixed turn": {0, 1, 2, 3}, "v": {0, 1, 9}}
    for arm_id, arm in enumerate(nmacs):
        for k in range(12):
            threatening = k < 10
            rows.append(
                dict(
                    status="ok",
                    arm_id=arm_id,
                    arm_name=arm,
                    encounter_index=k,
                    threatening=threatening,
                    nmac=threatening and k in nmacs[arm],
                    lowc=False,
                    maneuvered=arm != "unequipped" and (threatening or (arm == "v" and k == 11)),
                    min_separation_m=100.0,
                    max_path_deviation_m=50.0 * arm_id,
                    time_to_rejoin_s=5.0,
                    n_switches=2 * arm_id,
                )
            )
    df = pd.DataFrame(rows)
    for col in ("nmac", "lowc", "maneuvered", "threatening"):
        df[col] = df[col].astype("boolean")
    return df


def test_counts_ratios_and_induced_nmac():
    text = table(_runs())
    line = next(ln for ln in text.splitlines() if ln.startswith("| v |"))
    cells = [c.strip() for c in line.strip("|").split("|")]
    assert cells[1].startswith("3/10")
    assert cells[2].startswith("0.38")  # 3 / 8
    assert cells[3].startswith("0.75")  # 3 / 4, paired with fixed turn
    assert cells[4] == "1/10"  # encounter 9: an NMAC the unequipped host did not have
    assert cells[5] == "1/2"  # one of the two non-threatening encounters manoeuvred
    assert cells[6] == "100" and cells[7] == "4"


def test_the_per_run_csv_gives_the_same_table(tmp_path):
    from study.mc.variants import load_runs

    df = _runs()
    path = tmp_path / "runs.csv"
    df.to_csv(path, index=False)
    assert table(load_runs(str(path))) == table(df)


def test_a_study_may_name_a_sensor_profile_and_a_post_end_reading():
    import pytest

    from study.mc.arms import check_override

    assert check_override("variants-realistic.toml [sensor]", "sensor.profile", "realistic") == "realistic"
    with pytest.raises(ValueError, match="a string"):
        check_override("x.toml [sensor]", "sensor.profile", 3.0)
    assert check_override("x.toml [[arm]]", "saa.after_end", "hold") == "hold"
    with pytest.raises(ValueError, match="one of path, eq17, hold, latched_off"):
        check_override("x.toml [[arm]]", "saa.after_end", "circle")
