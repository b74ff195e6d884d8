"""Why an arm of the variant evaluation still has NMACs where the intruder was seen early (issue 14).

    python scripts/variant_nmac_causes.py docs/data/variant-eval.csv [arm] [study.toml]

For every NMAC of ``arm`` (default the looming variant) on the seen >= 10 s subset, the question is whether any
horizontal escape the host could fly would have avoided it, started at the first detection and at the arm's own
trigger. No flight: the host is a point at its design speed that, after a roll-in delay, turns at the bank-limited
rate (35 deg bank at 20 m/s: 0.34 rad/s) to a new heading 5-180 deg left or right and holds it, against the
intruder's designed track (the encounter set is drawn again from the study file, not flown). It is generous to
the airframe (no lag beyond the roll-in, no altitude loss, the intruder's track known). Classes:

    not triggered       the arm never manoeuvred
    detected late       no such escape from the first detection avoids the NMAC (sensor range x agility)
    triggered late      an escape from the first detection avoids it, none from the trigger
    escape failed       an escape from the trigger avoids it, the flown one did not; split by whether some
                        avoiding escape keeps the intruder inside the image while the host turns

The unequipped design separation is printed beside it (``design_sep_m``: the track against the straight host).

Second table: the arm's false manoeuvres (a manoeuvre on an encounter whose unequipped flight stayed outside twice
the NMAC cylinder) on the same subset, by the unequipped miss in intruder sizes (the looming thresholds: trigger
below 25, clear above 40) and by what started the manoeuvre: the envelope (the arm's avoidance began when that of
``variant: combined``, the same logic without looming, began: the flights are identical until the first
manoeuvre) or the looming near-miss trigger (earlier than the envelope, or where the envelope never acted).
"""

from __future__ import annotations

import math
import sys

import numpy as np
import pandas as pd

from study.encounter.metrics import NMAC_HORIZONTAL_M, NMAC_VERTICAL_M
from study.errors import SAAStudyError
from study.mc.encounter_set import INTRUDER_SPAN_M, encounters_of, load_study
from study.mc.variant_eval import VIEW_LEAD_S

BANK_RAD = math.radians(35.0)  # aircraft/host_uav/Systems/rate_autopilot.xml: bank command clipped to 0.611 rad
ROLL_IN_S = 0.6  # 35 deg at the roll loop's 1 rad/s limit
DT_S = 0.05
HALF_FOV_RAD = (math.radians(55.0), math.radians(35.0))  # the 110 x 70 deg camera, level, roll compensated


def escape(enc, t_start: float, turn_deg: float, omega: float) -> tuple[bool, float, bool]:
    """A turn of ``turn_deg`` (signed, right > 0) begun at ``t_start``: (NMAC, minimum 3-D separation m, the
    intruder stays inside the image, az within +-55 deg of the heading and el within +-35 deg, while the host
    turns: a rule that decides frame by frame has to see the intruder until its new heading is reached)."""
    t = np.arange(0.0, float(enc.intruder.t_s[-1]), DT_S)
    v = enc.host_speed_m_s
    after = np.clip(t - t_start - ROLL_IN_S, 0.0, None)
    psi = np.sign(turn_deg) * np.minimum(omega * after, math.radians(abs(turn_deg)))
    host = np.zeros((t.size, 3))
    host[1:, 0] = np.cumsum(v * np.cos(psi[:-1]) * DT_S)
    host[1:, 1] = np.cumsum(v * np.sin(psi[:-1]) * DT_S)
    host[:, 2] = -enc.host_altitude_m
    intr = np.column_stack([np.interp(t, enc.intruder.t_s, enc.intruder.position_ned_m[:, k]) for k in range(3)])
    rel = intr - host
    inside = (np.hypot(rel[:, 0], rel[:, 1]) < NMAC_HORIZONTAL_M) & (np.abs(rel[:, 2]) < NMAC_VERTICAL_M)
    dist = np.linalg.norm(rel, axis=1)
    k = int(np.argmin(dist))
    az = np.angle(np.exp(1j * (np.arctan2(rel[:, 1], rel[:, 0]) - psi)))
    el = np.arctan2(-rel[:, 2], np.hypot(rel[:, 0], rel[:, 1]))
    t_end = min(t_start + ROLL_IN_S + math.radians(abs(turn_deg)) / omega, float(t[k]))
    span = slice(int(np.searchsorted(t, t_start)), int(np.searchsorted(t, t_end)) + 1)
    in_view = bool(np.all((np.abs(az[span]) <= HALF_FOV_RAD[0]) & (np.abs(el[span]) <= HALF_FOV_RAD[1])))
    return bool(inside.any()), float(dist[k]), in_view


def avoidable(enc, t_start: float, omega: float) -> tuple[bool, bool, float]:
    """Some escape from ``t_start`` avoids the NMAC; some avoiding escape keeps the intruder in view; the largest
    minimum separation (m) of those in view (NaN: none)."""
    runs = [escape(enc, t_start, s * d, omega) for d in range(5, 181, 5) for s in (1, -1)]
    seen_seps = [sep for nmac, sep, seen in runs if not nmac and seen]
    return any(not nmac for nmac, _, _ in runs), bool(seen_seps), max(seen_seps, default=math.nan)


def main(argv: list[str]) -> int:
    if not argv:
        print("usage: python scripts/variant_nmac_causes.py RESULTS.csv [arm] [study.toml]", file=sys.stderr)
        return 2
    csv = argv[0]
    arm = argv[1] if len(argv) > 1 else "variant: looming"
    study = load_study(argv[2] if len(argv) > 2 else "study/studies/variant-eval.toml")
    r = pd.read_csv(csv)
    u = r[r["arm"] == r["arm"].iloc[0]].set_index("encounter")
    a = r[r["arm"] == arm].set_index("encounter")
    bad = set(r.loc[r["failed"].astype(bool), "encounter"])
    idx = [i for i in a.index if i in u.index and i not in bad]
    u, a = u.loc[idx], a.loc[idx]
    seen = u["first_detect_s"] <= u["t_cpa_s"] - VIEW_LEAD_S
    hits = a.index[seen & a["nmac"].astype(bool)]
    encs = encounters_of(study, int(max(hits)) + 1) if len(hits) else []
    omega = 9.80665 * math.tan(BANK_RAD) / study.base.host.airspeed_m_s
    rows = []
    for i in hits:
        enc, run = encs[i], a.loc[i]
        best = math.nan
        if not bool(run["maneuvered"]):
            cause = "not triggered"
        elif not avoidable(enc, float(u.loc[i, "first_detect_s"]), omega)[0]:
            cause = "detected late"
        else:
            can, in_view, best = avoidable(enc, float(run["avoid_start_s"]), omega)
            cause = (
                "triggered late"
                if not can
                else "escape failed (an escape in view existed)"
                if in_view
                else "escape failed (every escape loses the intruder from the view)"
            )
        rows.append(
            dict(
                encounter=i,
                cause=cause,
                w=float(u.loc[i, "weight"] * u.loc[i, "flux_weight_m_s"]),
                induced=not bool(u.loc[i, "nmac"]),
                model=u.loc[i, "intruder_model"],
                rel_heading_deg=round(math.degrees(enc.relative_heading_rad)),
                detect_lead_s=round(float(u.loc[i, "t_cpa_s"] - u.loc[i, "first_detect_s"]), 1),
                trigger_lead_s=round(float(u.loc[i, "t_cpa_s"] - run["avoid_start_s"]), 1),
                unequipped_sep_m=round(float(u.loc[i, "min_separation_m"])),
                design_sep_m=round(escape(enc, math.inf, 0.0, omega)[1]),
                sep_m=round(float(run["min_separation_m"])),
                cross_track_m=round(float(run["max_cross_track_m"])),
                best_in_view_sep_m=round(best) if math.isfinite(best) else None,
                switches=int(run["n_switches"]),
            )
        )
    t = pd.DataFrame(rows)
    pd.set_option("display.width", 200)
    print(
        f"{arm}: {len(hits)} NMACs on the seen >= 10 s subset ({int(seen.sum())} encounters); "
        f"turn rate {omega:.3f} rad/s after {ROLL_IN_S} s"
    )
    if len(t):
        print(t.sort_values(["cause", "w"], ascending=[True, False]).to_string(index=False))
        g = t.groupby("cause").agg(count=("w", "size"), weight=("w", "sum"))
        g["weight_share"] = (g["weight"] / g["weight"].sum()).round(2)
        print(g.to_string())
    false_manoeuvres(r, arm, idx, seen)
    return 0


def false_manoeuvres(r: pd.DataFrame, arm: str, idx, seen, envelope_arm: str = "variant: combined") -> None:
    by = {name: r[r["arm"] == name].set_index("encounter").loc[idx] for name in (r["arm"].iloc[0], arm, envelope_arm)}
    u, a, env = by[r["arm"].iloc[0]], by[arm], by[envelope_arm]
    safe = seen & ~u["near_2x"].astype(bool)
    sizes = u["min_separation_m"] / u["intruder_model"].map(INTRUDER_SPAN_M)
    same = (a["avoid_start_s"] - env["avoid_start_s"]).abs() < 0.05
    t = pd.DataFrame(
        {
            "miss": pd.cut(sizes, [0, 25, 40, np.inf], labels=["< 25 sizes", "25-40", "> 40"]),
            "horizontal miss": np.where(u["horizontal_sep_m"] < NMAC_HORIZONTAL_M, "< 500 ft", ">= 500 ft"),
            "manoeuvred": a["maneuvered"].astype(bool),
            "started by": np.where(~a["maneuvered"].astype(bool), "-", np.where(same, "envelope", "looming")),
            "w": u["weight"] * u["flux_weight_m_s"],
        }
    )[safe]
    print(f"\n{arm}: false manoeuvres on the seen >= 10 s subset: {int(t['manoeuvred'].sum())}/{len(t)}")
    print(t.groupby(["miss", "horizontal miss", "started by"], observed=True).agg(count=("w", "size")).to_string())


if __name__ == "__main__":
    try:
        sys.exit(main(sys.argv[1:]))
    except (OSError, KeyError, IndexError, SAAStudyError) as exc:
        print(f"error: {sys.argv[1:]}: {exc}", file=sys.stderr)
        sys.exit(2)
