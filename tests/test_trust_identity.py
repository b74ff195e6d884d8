"""Inputs identified by content (issue 23, item 2): a store records the bytes of every file its study reads (base
scenario, encounter table, model file, sensor profiles; the code and the packaged model files by the code
identity), and ``--resume`` after any of them changed is refused, naming what differed, unless asked for."""

import shutil
import tomllib
from pathlib import Path

import pandas as pd
import pytest

from study.cli import main
from study.identity import ROOT, changed_inputs, hashed_files, input_digests
from study.mc.encounter_study import parse_encounter_study
from study.mc.runner import fly_one
from study.mc.store import ResultStore, StoreError
from tests.test_encounter_study import reduced_text
from tests.test_trust_doors import table_study
from tests.test_trust_outputs import one_line_error

FAKE = "tests.test_mc_flights:fake_fly"
HEAD_ON = ROOT / "study" / "scenarios" / "paper-1-head-on.toml"


def flown_store(study_path: Path) -> Path:
    """Every run of the study in a store (fake flight): a resume then has nothing to fly, only checks to make."""
    study = parse_encounter_study(str(study_path), study_path.read_text())
    out = study_path.with_suffix(".sqlite")
    with ResultStore(out) as st:
        st.initialise(study, resume=False)
        for i in range(study.n_encounters):
            st.write_runs([fly_one(study, i, arm, FAKE) for arm in study.arms])
    return out


def resume(study_path: Path, out: Path, *extra: str) -> int:
    return main(["mc", str(study_path), "--out", str(out), "--resume", "--no-progress", "--flight", FAKE, *extra])


def saa_mc_table_study(tmp_path) -> Path:
    """An saa mc study over a 2-encounter table ``set.csv`` (the serial runner's table study, two arms)."""
    serial = tomllib.loads(table_study(tmp_path).read_text())
    arms = "".join(
        f'[[arm]]\nname = "{a["name"]}"\nsaa = {str(a.get("saa", True)).lower()}\n' for a in serial["arm"][:2]
    )
    path = tmp_path / "mc.toml"
    path.write_text('[encounters]\nsource = "table"\ntable = "set.csv"\nn = 2\n[host]\nairspeed_m_s = 20.0\n' + arms)
    return path


def test_resume_after_the_encounter_table_changed_is_refused_naming_it(tmp_path, capsys):
    study = saa_mc_table_study(tmp_path)
    out = flown_store(study)
    assert resume(study, out) == 0  # the same bytes: nothing to fly, accepted
    capsys.readouterr()
    table = tmp_path / "set.csv"
    frame = pd.read_csv(table)
    frame.loc[frame["encounter_id"] == 0, "weight"] *= 2.0  # one encounter's importance weight differs
    frame.to_csv(table, index=False)
    assert resume(study, out) == 2
    one_line_error(capsys, str(out), f"encounter table {table} changed (sha256 ", "--allow-changed-inputs")
    assert resume(study, out, "--allow-changed-inputs") == 0  # asked for: continued, the new bytes recorded
    capsys.readouterr()
    assert resume(study, out) == 0


def test_resume_after_the_model_file_or_the_base_scenario_changed_is_refused(tmp_path):
    model = tmp_path / "model.txt"
    shutil.copyfile(ROOT / "study" / "airspace" / "models" / "uncor_1200only_fwse_v1p2.txt", model)
    scenario = tmp_path / "base.toml"
    shutil.copyfile(HEAD_ON, scenario)
    text = reduced_text(2).replace('model = "fwse"', f'model = "{model}"')
    study_path = tmp_path / "s.toml"
    study_path.write_text(text.replace('scenario = "paper-1-head-on"', f'scenario = "{scenario}"'))
    assert 'scenario = "' in study_path.read_text() and str(scenario) in study_path.read_text()
    out = flown_store(study_path)
    study = parse_encounter_study(str(study_path), study_path.read_text())
    assert set(study.inputs()) == {"base scenario", "encounter model file", "sensor profile 'realistic'"}
    for path, edit in ((model, "\n"), (scenario, "\n# an edit\n")):
        original = path.read_bytes()
        path.write_bytes(original + edit.encode())  # parses the same; other bytes
        st = ResultStore(out)
        with pytest.raises(StoreError, match=rf"{path} changed \(sha256 \w+ -> \w+\).*--allow-changed-inputs"):
            st.initialise(study, resume=True)
        st.close()
        path.write_bytes(original)
    with ResultStore(out) as st:
        st.initialise(study, resume=True)  # restored: accepted


def test_resume_after_a_sensor_profile_changed_is_refused(tmp_path, monkeypatch):
    import study.world.sensing.sensor_profile as sp

    profiles = tmp_path / "profiles"
    shutil.copytree(sp.PROFILE_DIR, profiles)
    monkeypatch.setattr(sp, "PROFILE_DIR", profiles)
    sp.load_profile.cache_clear()
    study_path = tmp_path / "s.toml"
    study_path.write_text(reduced_text(2))
    out = flown_store(study_path)
    study = parse_encounter_study(str(study_path), study_path.read_text())
    (profiles / "realistic.toml").write_text((profiles / "realistic.toml").read_text() + "\n# re-calibrated\n")
    st = ResultStore(out)
    with pytest.raises(StoreError, match=r"sensor profile 'realistic' \S+realistic.toml changed"):
        st.initialise(study, resume=True)
    st.initialise(study, resume=True, allow_other_code=True)
    st.close()
    sp.load_profile.cache_clear()


def test_a_store_that_recorded_no_inputs_counts_as_changed(tmp_path):
    import sqlite3

    study_path = tmp_path / "s.toml"
    study_path.write_text(reduced_text(2))
    out = flown_store(study_path)
    conn = sqlite3.connect(out)
    conn.execute("DELETE FROM inputs")  # what a store of an older saa mc holds
    conn.commit()
    conn.close()
    study = parse_encounter_study(str(study_path), study_path.read_text())
    with ResultStore(out) as st, pytest.raises(StoreError, match="its inputs were not recorded"):
        st.initialise(study, resume=True)


def test_the_code_identity_covers_every_file_that_can_change_a_number():
    files = {p.relative_to(ROOT).as_posix() for p in hashed_files()}
    for pattern in ("study/airspace/models/*.txt", "study/world/sensing/profiles/*.toml", "study/scenarios/*.toml"):
        shipped = {p.relative_to(ROOT).as_posix() for p in ROOT.glob(pattern)}
        assert shipped and shipped <= files, pattern
    assert "aircraft/host_uav/host_uav.xml" in files and "aircraft/trim-envelopes.toml" in files


def test_changed_inputs_names_each_difference():
    old = {"encounter table": ("a.csv", "1111"), "base scenario": ("b.toml", "2222")}
    new = {"encounter table": ("./a.csv", "1111"), "sensor profile 'x'": ("x.toml", "3333")}
    assert changed_inputs(old, new) == [
        "base scenario b.toml is no longer read",
        "sensor profile 'x' x.toml was not read before",
    ]  # the table: the same bytes under another spelling of its path
    assert changed_inputs(old, old) == []
    assert input_digests.__doc__ and "sha256" in input_digests.__doc__
