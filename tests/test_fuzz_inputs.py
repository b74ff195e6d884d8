"""Fuzzing the shipped scenario and study files: every field of every file is deleted, given the wrong type, NaN,
an extreme value, and a neighbouring unknown key. Each mutant must either load (validation only: nothing is
flown) or be refused with one line naming the file and the field; no other exception (a traceback), and nothing
written beside it."""

import math
import tomllib
from pathlib import Path

import pytest
import tomli_w

from study.encounter.scenario import SCENARIO_DIR, ScenarioError, load_scenario
from study.mc.studyfile import StudyError, load_study

STUDY_DIR = Path(__file__).resolve().parents[1] / "study" / "studies"
# every saa mc study file: sampled studies ([study]) and encounter sets ([encounters], e.g. uncor.toml)
FILES = sorted(SCENARIO_DIR.glob("*.toml")) + [
    p for p in sorted(STUDY_DIR.glob("*.toml")) if {"study", "encounters"} & set(tomllib.loads(p.read_text()))
]
# No shipped scenario gives the host a route; this one is the head-on with two waypoints, so that every point and
# coordinate of [host] waypoints_ned_m is fuzzed too.
ROUTE_FILE = (
    "head-on-route.toml",
    SCENARIO_DIR / "paper-1-head-on.toml",
    {"waypoints_ned_m": [[500.0, 0.0, -300.0], [500.0, 1500.0, -300.0]]},
)
CASES = [(f.name, f, {}) for f in FILES] + [ROUTE_FILE]
UNKNOWN = "zz_not_a_field"
_MISSING = object()


def leaves(node, path=()):
    """Every field path of a parsed TOML document: table keys (and the tables themselves) and list items."""
    if isinstance(node, dict):
        for key, value in node.items():
            yield (*path, key)
            yield from leaves(value, (*path, key))
    elif isinstance(node, list):
        for k, value in enumerate(node):
            yield (*path, k)
            yield from leaves(value, (*path, k))


def alone(doc, path):
    """For a field inside one ``[[arm]]``: the document with that arm only, and the path into it; for any other
    field the document with its first three arms. Arms are validated one by one; the other arms of the stress
    study (38) would only make the test slow."""
    if len(path) >= 2 and path[0] == "arm" and isinstance(path[1], int):
        return {**doc, "arm": [doc["arm"][path[1]]]}, ("arm", 0, *path[2:])
    if isinstance(doc.get("arm"), list) and path[0] != "arm":
        return {**doc, "arm": doc["arm"][:3]}, path
    return doc, path


def mutated(doc, path, value):
    """A deep copy of ``doc`` with the field at ``path`` replaced by ``value`` (deleted for ``_MISSING``)."""
    doc = tomllib.loads(tomli_w.dumps(doc))
    parent = doc
    for key in path[:-1]:
        parent = parent[key]
    if value is _MISSING:
        del parent[path[-1]]
    else:
        parent[path[-1]] = value
    return doc


def mutants(doc):
    """(label, field names that a refusal may cite, document) for every field and every kind of damage."""
    for path in leaves(doc):
        names = {str(k) for k in path if isinstance(k, str)}
        target = doc
        for key in path:
            target = target[key]
        label = ".".join(map(str, path))
        base, path = alone(doc, path)
        yield f"delete {label}", names, mutated(base, path, _MISSING)
        wrong = 1 if isinstance(target, str) else "not a number"
        extreme = -1e308 if isinstance(target, int | float) and target < 0 else 1e308
        for tag, value in (("wrong type", wrong), ("NaN", math.nan), ("extreme", extreme)):
            yield f"{tag} {label}", names, mutated(base, path, value)
        if isinstance(target, dict):
            yield f"unknown key in {label}", names | {UNKNOWN}, mutated(base, (*path, UNKNOWN), 1.0)
    for table in doc:
        if isinstance(doc[table], dict):
            yield f"unknown key in [{table}]", {table, UNKNOWN}, mutated(doc, (table, UNKNOWN), 1.0)
    yield "unknown table", {UNKNOWN}, mutated(doc, (UNKNOWN,), {"a": 1})


@pytest.mark.parametrize(("name", "original", "host_fields"), CASES, ids=[c[0] for c in CASES])
def test_every_mutant_loads_or_is_refused_in_one_line_naming_file_and_field(name, original, host_fields, tmp_path):
    loader, refused = (load_study, StudyError) if original.parent == STUDY_DIR else (load_scenario, ScenarioError)
    doc = tomllib.loads(original.read_text())
    doc["host"].update(host_fields)
    path = tmp_path / name
    counts = {"loaded": 0, "refused": 0}
    problems = []
    for label, names, mutant in mutants(doc):
        try:
            text = tomli_w.dumps(mutant)
        except (TypeError, ValueError):  # not expressible in TOML (e.g. an empty key); no user can write it
            continue
        path.write_text(text)
        try:
            loader(path)
            counts["loaded"] += 1
        except refused as exc:
            message = str(exc)
            counts["refused"] += 1
            if "\n" in message.strip() or str(path) not in message or not any(n in message for n in names):
                problems.append(f"{label}: unhelpful refusal {message!r}")
        except Exception as exc:  # anything else reaches the user as a traceback
            problems.append(f"{label}: {type(exc).__name__}: {exc}")
        assert sorted(p.name for p in tmp_path.iterdir()) == [name], f"{label} wrote files"
    print(f"FUZZ {name}: {sum(counts.values())} probes, {len(problems)} tracebacks or unhelpful refusals, 0 data lost")
    assert not problems, f"{len(problems)} of {sum(counts.values())} mutants:\n" + "\n".join(problems[:40])
    assert counts["refused"] > 0.5 * sum(counts.values())  # the damage is real: most mutants must be refused
