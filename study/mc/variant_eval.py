"""The method variants judged on MIT LL weighted encounters with realistic sensing (issue 14, item 3).

    saa variant-eval study/studies/variant-eval.toml --out eval.csv [--n N] [--start I]
    saa variant-eval eval.csv [more.csv ...]     # the tables again, from (partial) results

(``python -m study.mc.variant_eval`` is the same command.)

The study file is an encounter-set study (``study.mc.encounter_set``: ``[encounters]``, ``[host]``, ``[[arm]]``)
whose arms may also carry ``options = {...}``, the avoidance logic's constructor options (a variant's parameters:
how a tuning set tries values without new named presets). Every encounter is flown once per arm on the same
intruder track and seed; one CSV row per (encounter, arm) with ``study.mc.encounter_set``'s columns plus the
per-run quantities below. Protocol, definitions and results: ``docs/method-variants.md``.

Per run (``run_quantities``):
    first_in_view_s     first frame at which the intruder's true bearing lies inside the camera's image
    first_detect_s      first frame with a true (not false-alarm) detection delivered
    t_cpa_s             time of the minimum separation
    max_cross_track_m   largest horizontal distance from the planned path (a straight line)
    rms_cross_track_m   its root mean square over the whole flight (every arm of an encounter flies as long)
    time_off_path_s     time spent more than ``OFF_PATH_M`` from the planned path (3-D distance)
    near_2x             the intruder came inside twice the NMAC cylinder (1000 ft horizontally and 200 ft
                        vertically at the same time)
Per encounter, from its unequipped run (the same for every arm, so the subsets are paired):
    view_10s            the camera first detected the intruder at least ``VIEW_LEAD_S`` before the unequipped
                        closest approach (the subset the issue's target is set on). "In view" is read as seen:
                        a GA intruder is inside the field of view from t = 0 in a third of the encounters, kilometres
                        away and undetectable, so the geometric reading would not select what the method can act on
    fov_10s             the geometric reading, kept for comparison: inside the image at least ``VIEW_LEAD_S``
                        before the unequipped closest approach
    threat              the unequipped host came inside twice the NMAC cylinder (``near_2x``); a manoeuvre on an
                        encounter with threat False is a *false manoeuvre*. Well clear (2000 ft / 250 ft), the
                        usual line, is lost unequipped in ~97 % of these encounters (the design puts every one
                        within +-2000 ft / +-300 ft at t_ca), which leaves too few non-threats to count; the
                        well-clear reading is reported beside it (``false_man_wc``)
An *induced NMAC* is an NMAC on an encounter whose unequipped flight had none.
"""

from __future__ import annotations

import math
import sys
import time
import tomllib
from pathlib import Path

import numpy as np
import pandas as pd

from study.encounter.engine import run_encounter
from study.encounter.metrics import (
    NMAC_HORIZONTAL_M,
    NMAC_VERTICAL_M,
    cylinder_violated,
    planned_path_deviation_m,
)
from study.errors import SAAStudyError
from study.mc.encounter_set import RESULT_COLUMNS as RUNNER_COLUMNS
from study.mc.encounter_set import (
    EncounterStudy,
    EncounterStudyError,
    encounter_scenario,
    encounters_of,
    result_row,
)
from study.mc.encounter_set import read_results as read_runner_results
from study.mc.stats import BOOTSTRAP_REPLICATES, effective_sample_size, weighted_paired_summary
from study.outputs import write_output

VIEW_LEAD_S = 10.0
OFF_PATH_M = 15.0
FIXED_TURN = "baseline: fixed turn"


def arm_options(path: str | Path) -> dict[str, dict]:
    """``options`` of each ``[[arm]]`` by name (empty for arms without); a non-table is refused in one line."""
    doc = tomllib.loads(Path(path).read_text())
    out = {}
    for a in doc.get("arm", []):
        opts = a.get("options", {})
        if not isinstance(opts, dict):
            raise EncounterStudyError(f"{path}: [[arm]] {a.get('name')!r}: options must be a table, got {opts!r}")
        out[str(a["name"])] = opts
    return out


def run_quantities(res, camera) -> dict:
    """The per-run quantities of the module docstring from one ``EncounterResult``."""
    log = res.log
    t = log.t_s
    az, el = log.true_bearing_rad[:, 0], log.true_bearing_rad[:, 1]
    in_view = np.array([bool(np.isfinite(a + e)) and camera.in_view(a, e) for a, e in zip(az, el, strict=True)])
    detected = np.isfinite(log.detection_px[:, 0]) & ~log.detection_false
    rel = log.host_position_ned_m - log.path_origin_ned_m
    d = np.asarray(log.path_direction_ned, float)
    d_h = d[:2] / np.linalg.norm(d[:2])
    cross = np.abs(rel[:, 0] * d_h[1] - rel[:, 1] * d_h[0])
    dev = planned_path_deviation_m(log)
    dt = float(np.median(np.diff(t))) if t.size > 1 else 0.0
    rel_int = log.intruder_position_ned_m - log.host_position_ned_m
    return dict(
        first_in_view_s=float(t[in_view][0]) if in_view.any() else math.nan,
        first_detect_s=float(t[detected][0]) if detected.any() else math.nan,
        t_cpa_s=float(res.metrics.t_min_s),
        max_cross_track_m=float(cross.max()) if cross.size else math.nan,
        rms_cross_track_m=float(np.sqrt(np.mean(cross**2))) if cross.size else math.nan,
        time_off_path_s=float(np.sum(dev > OFF_PATH_M) * dt),
        n_switches=int(res.metrics.n_switches),
        avoid_start_s=float(res.metrics.avoid_start_s),
        near_2x=bool(cylinder_violated(rel_int, 2.0 * NMAC_HORIZONTAL_M, 2.0 * NMAC_VERTICAL_M)),
    )


def fly(
    study: EncounterStudy, options: dict[str, dict], start: int, n: int, out: Path | None, log=sys.stderr
) -> pd.DataFrame:
    encounters = encounters_of(study, start + n)[start:]
    rows = []
    t0 = time.perf_counter()
    for j, enc in enumerate(encounters):
        i = start + j
        scenario, track = encounter_scenario(study.base, enc, i)
        camera = scenario.sensor.camera()
        for arm in study.arms:
            row = {
                "encounter": i,
                "arm": arm.name,
                "intruder_model": scenario.intruder.aircraft,
                **{
                    k: getattr(enc, k)
                    for k in ("tca_s", "hmd_m", "vmd_m", "relative_heading_rad", "weight", "flux_weight_m_s")
                },
            }
            try:
                res = run_encounter(
                    arm.apply(scenario), intruder_track=track, logic_options=options.get(arm.name) or None
                )
                row.update(result_row(res), **run_quantities(res, camera))
            except SAAStudyError as exc:
                row.update(outcome="error", failed=True, error=str(exc)[:200])
            rows.append(row)
        if out is not None:  # whole or not at all (study.outputs)
            frame = pd.DataFrame(rows)
            write_output(out, lambda tmp, frame=frame: frame.to_csv(tmp, index=False), "results CSV")
        print(f"{j + 1}/{len(encounters)} encounters, {time.perf_counter() - t0:.0f} s", file=log, flush=True)
    return pd.DataFrame(rows)


# --- the tables -------------------------------------------------------------------------------------------------


def _pivot(ok: pd.DataFrame, col: str, encs, arms) -> np.ndarray:
    return ok.pivot(index="encounter", columns="arm", values=col).loc[encs, arms].to_numpy(float)


def evaluate(
    results: pd.DataFrame, subset: str = "all", seed: int = 0, replicates: int = BOOTSTRAP_REPLICATES
) -> pd.DataFrame:
    """Per arm on ``subset`` ("all", "view_10s" or "fov_10s"): n, ESS, failed, weighted P(NMAC), the risk ratios against
    unequipped and against the fixed-turn baseline, induced-NMAC and false-manoeuvre rates (all with 95 % paired
    bootstrap intervals over encounters, one resample shared by all arms and metrics:
    ``study.mc.stats.weighted_paired_summary``), and the weighted means of the path deviations."""
    arms = list(dict.fromkeys(results["arm"]))
    ok, encs, first = _subset(results, subset, arms)
    w = (first["weight"] * first["flux_weight_m_s"]).to_numpy(float)
    nmac = _pivot(ok, "nmac", encs, arms)
    base = nmac[:, [0]]
    threat = first["near_2x"].astype(bool).to_numpy()
    threat_wc = first["lowc"].astype(bool).to_numpy()
    events = {"nmac": nmac, "induced": nmac * (1.0 - base), "false_man": _pivot(ok, "maneuvered", encs, arms)}
    reference = {}
    if FIXED_TURN in arms:
        events["nmac_vs_fixed"], reference["nmac_vs_fixed"] = nmac, arms.index(FIXED_TURN)
    s = weighted_paired_summary(events, w, seed, replicates, reference=reference, masks={"false_man": ~threat})
    man = events["false_man"]
    rows = []
    for a, arm in enumerate(arms):
        runs = results[(results["arm"] == arm)]
        nm, ind, fm = s["nmac"][a], s["induced"][a], s["false_man"][a]
        row = {
            "arm": arm,
            "subset": subset,
            "n": int(encs.size),
            "ess": effective_sample_size(w),
            "failed": int(runs["failed"].astype(bool).sum()),
            "nmac_count": nm["count"],
            "p_nmac": nm["rate"],
            "p_nmac_lo": nm["lo"],
            "p_nmac_hi": nm["hi"],
            "rr": nm["ratio"],
            "rr_lo": nm["ratio_lo"],
            "rr_hi": nm["ratio_hi"],
        }
        if "nmac_vs_fixed" in s and arm != FIXED_TURN:
            f = s["nmac_vs_fixed"][a]
            row["rr_fixed"], row["rr_fixed_lo"], row["rr_fixed_hi"] = f["ratio"], f["ratio_lo"], f["ratio_hi"]
        row.update(
            induced_count=ind["count"],
            p_induced=ind["rate"],
            p_induced_lo=ind["lo"],
            p_induced_hi=ind["hi"],
            false_man_k=fm["count"],
            false_man_n=int((~threat).sum()),
            p_false_man=fm["rate"],
            p_false_man_lo=fm["lo"],
            p_false_man_hi=fm["hi"],
            false_man_wc_k=int((man[:, a] * ~threat_wc).sum()),
            false_man_wc_n=int((~threat_wc).sum()),
        )
        for col in ("max_cross_track_m", "rms_cross_track_m", "time_off_path_s"):
            row[col] = float(np.average(_pivot(ok, col, encs, arms)[:, a], weights=w))
        rows.append(row)
    return pd.DataFrame(rows)


def _subset(results: pd.DataFrame, subset: str, arms: list[str]):
    """The runs of the encounters flown in every arm, those encounters of ``subset`` and their unequipped rows."""
    failed_enc = set(results.loc[results["failed"].astype(bool), "encounter"])
    ok = results[~results["encounter"].isin(failed_enc)]
    complete = ok.groupby("encounter")["arm"].nunique() == len(arms)
    encs = np.array(sorted(complete[complete].index))
    first = ok[ok["arm"] == arms[0]].set_index("encounter").loc[encs]
    column = {"view_10s": "first_detect_s", "fov_10s": "first_in_view_s"}
    if subset in column:
        keep = (first[column[subset]] <= first["t_cpa_s"] - VIEW_LEAD_S).to_numpy()
        encs, first = encs[keep], first[keep]
    elif subset != "all":
        raise ValueError(f"subset must be 'all', 'view_10s' or 'fov_10s', got {subset!r}")
    if encs.size == 0:
        raise EncounterStudyError(f"no complete encounter in subset {subset!r}")
    return ok, encs, first


def _ci(p, lo, hi, digits=3) -> str:
    if p is None or (isinstance(p, float) and math.isnan(p)):
        return "n/a"
    return f"{p:.{digits}f} [{lo:.{digits}f}, {hi:.{digits}f}]"


def markdown(table: pd.DataFrame) -> str:
    """The docs table of one subset."""
    head = (
        "| arm | n (ESS) | failed | P(NMAC) | NMAC count | RR vs unequipped | RR vs fixed turn | induced NMAC "
        "(count) | false manoeuvre (k/n) | false man. well clear | max / RMS cross-track (m) | time off path (s) |"
    )
    lines = [head, "|" + "---|" * 12]
    for _, r in table.iterrows():
        fixed = _ci(r.get("rr_fixed"), r.get("rr_fixed_lo"), r.get("rr_fixed_hi"), 2) if "rr_fixed" in r else "-"
        if r["arm"] == FIXED_TURN:
            fixed = "-"
        p_nmac = _ci(r["p_nmac"], r["p_nmac_lo"], r["p_nmac_hi"])
        induced = _ci(r["p_induced"], r["p_induced_lo"], r["p_induced_hi"])
        false_man = _ci(r["p_false_man"], r["p_false_man_lo"], r["p_false_man_hi"], 2)
        lines.append(
            f"| {r['arm']} | {r['n']} ({r['ess']:.1f}) | {r['failed']} | {p_nmac} | {r['nmac_count']} | "
            f"{_ci(r['rr'], r['rr_lo'], r['rr_hi'], 2)} | {fixed} | {induced} ({r['induced_count']}) | "
            f"{false_man} ({r['false_man_k']}/{r['false_man_n']}) | {r['false_man_wc_k']}/{r['false_man_wc_n']} | "
            f"{r['max_cross_track_m']:.0f} / {r['rms_cross_track_m']:.0f} | {r['time_off_path_s']:.1f} |"
        )
    return "\n".join(lines)


RESULT_COLUMNS = {**RUNNER_COLUMNS, "maneuvered": "flag", "near_2x": "flag"}


def read_results(paths: list[str | Path]) -> pd.DataFrame:
    """Results CSVs of ``fly``, checked column by column (``study.mc.encounter_set.read_results``)."""
    return read_runner_results(paths, RESULT_COLUMNS)


if __name__ == "__main__":  # the old entry point: the same as ``saa variant-eval`` (study/cli/variant_eval.py)
    from study.cli import main

    sys.exit(main(["variant-eval", *sys.argv[1:]]))
