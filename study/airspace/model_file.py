"""Reader of MIT Lincoln Laboratory encounter-model parameter files (the ``uncor_*.txt`` format).

A file has ten sections, each a ``# name`` line followed by its data (``models/README.md``):
labels, DAG adjacency (row = parent, column = child), cardinalities ``r`` and counts ``N`` of the initial network,
the same four for the dynamic (transition) network, then bin ``boundaries`` and ``resample_rates``.

Count layout, checked here and by ``tests/test_airspace_model.py``: variable i's counts are a matrix of r_i rows
(its values) by q_i = prod(r of its parents) columns (parent configurations), stored column-major; a configuration's
index enumerates the parents (in ascending variable order) with the first parent varying fastest. The file holds
counts for every initial variable but, in the transition network, only for the variables at t+1: the others are
given at each step. Every size is verified against the product of parent cardinalities, so a file that does not fit
its own graph is refused with a one-line error.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from study.errors import SAAStudyError

SECTIONS = (
    "labels_initial",
    "G_initial",
    "r_initial",
    "N_initial",
    "labels_transition",
    "G_transition",
    "r_transition",
    "N_transition",
    "boundaries",
    "resample_rates",
)


class ModelFileError(SAAStudyError):
    """A parameter file that does not follow the format (names the file and the section)."""


@dataclass(frozen=True)
class Network:
    """One discrete Bayesian network: ``counts[i]`` is (r_i, q_i), or None for a variable given from outside."""

    labels: tuple[str, ...]
    parents: tuple[tuple[int, ...], ...]  # ascending variable indices
    cardinality: np.ndarray  # r_i
    counts: tuple[np.ndarray | None, ...]

    def config_index(self, i: int, values: np.ndarray) -> int:
        """Column of ``counts[i]`` for the parents' 0-based ``values`` (the full state vector): first parent
        fastest."""
        j, stride = 0, 1
        for p in self.parents[i]:
            j += int(values[p]) * stride
            stride *= int(self.cardinality[p])
        return j

    def order(self) -> list[int]:
        """A topological order of the variables (parents before children)."""
        done: list[int] = []
        pending = list(range(len(self.labels)))
        while pending:
            ready = [i for i in pending if all(p in done for p in self.parents[i])]
            if not ready:
                raise ValueError("graph has a cycle")
            done.extend(ready)
            pending = [i for i in pending if i not in ready]
        return done


@dataclass(frozen=True)
class EncounterModelFile:
    path: Path
    initial: Network
    transition: Network
    boundaries: tuple[np.ndarray | None, ...]  # bin edges of each initial variable (None: categorical), file units
    resample_rates: np.ndarray  # probability per second of re-drawing each initial variable inside its bin
    temporal_map: tuple[tuple[int, int], ...]  # (index at t, index at t+1) in the transition network

    def index(self, label: str) -> int:
        return self.initial.labels.index(label)


def _sections(path: Path) -> dict[str, list[str]]:
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise ModelFileError(f"{path}: cannot read ({exc.strerror})") from None
    except UnicodeDecodeError:
        raise ModelFileError(f"{path}: not an MIT LL model file (not text)") from None
    found: dict[str, list[str]] = {}
    current = None
    for line in text.splitlines():
        if line.startswith("#"):
            current = line[1:].strip()
            found[current] = []
        elif current is not None and line.strip():
            found[current].append(line)
    names = tuple(found)
    if names != SECTIONS:
        raise ModelFileError(f"{path}: sections {', '.join(names) or 'none'}; expected {', '.join(SECTIONS)}")
    return found


def _numbers(path: Path, section: str, lines: list[str]) -> np.ndarray:
    try:
        return np.array(" ".join(lines).split(), dtype=float)
    except ValueError:
        raise ModelFileError(f"{path}: section {section}: non-numeric entry") from None


def _labels(lines: list[str]) -> tuple[str, ...]:
    return tuple(s.strip().strip('"') for s in " ".join(lines).split(",") if s.strip())


def _network(path: Path, sec: dict[str, list[str]], kind: str, stored: range) -> Network:
    labels = _labels(sec[f"labels_{kind}"])
    n = len(labels)
    adj = _numbers(path, f"G_{kind}", sec[f"G_{kind}"])
    if adj.size != n * n or not np.all((adj == 0) | (adj == 1)):
        raise ModelFileError(f"{path}: section G_{kind}: need a {n} x {n} 0/1 matrix, got {adj.size} entries")
    adj = adj.reshape(n, n).astype(bool)
    r = _numbers(path, f"r_{kind}", sec[f"r_{kind}"])
    if r.size != n or np.any(r < 1) or np.any(r != np.round(r)):
        raise ModelFileError(f"{path}: section r_{kind}: need {n} positive integers, got {r.tolist()}")
    r = r.astype(int)
    parents = tuple(tuple(int(p) for p in np.nonzero(adj[:, i])[0]) for i in range(n))
    flat = _numbers(path, f"N_{kind}", sec[f"N_{kind}"])
    sizes = [int(r[i] * np.prod(r[list(parents[i])])) if i in stored else 0 for i in range(n)]
    if flat.size != sum(sizes):
        raise ModelFileError(
            f"{path}: section N_{kind}: {flat.size} counts, but the graph and cardinalities need {sum(sizes)} "
            f"(r_i x prod(r of parents) for variables {stored.start + 1}-{stored.stop})"
        )
    if np.any(flat < 0) or not np.all(np.isfinite(flat)):
        raise ModelFileError(f"{path}: section N_{kind}: counts must be finite and >= 0")
    counts: list[np.ndarray | None] = []
    at = 0
    for i in range(n):
        if i not in stored:
            counts.append(None)
            continue
        block = flat[at : at + sizes[i]]
        at += sizes[i]
        counts.append(block.reshape(r[i], -1, order="F"))  # column-major, r_i rows
    return Network(labels, parents, r, tuple(counts))


def read_model(path: str | Path) -> EncounterModelFile:
    """Parse and validate one parameter file."""
    path = Path(path)
    sec = _sections(path)
    n_init = len(_labels(sec["labels_initial"]))
    initial = _network(path, sec, "initial", range(n_init))
    n_trans = len(_labels(sec["labels_transition"]))
    transition = _network(path, sec, "transition", range(n_init, n_trans))
    if tuple(s.replace("(t)", "").strip() for s in transition.labels[:n_init]) != initial.labels:
        raise ModelFileError(f"{path}: labels_transition must start with the initial variables")
    if not np.array_equal(transition.cardinality[:n_init], initial.cardinality):
        raise ModelFileError(f"{path}: r_transition must start with r_initial")
    temporal = []
    for i, label in enumerate(transition.labels):
        if label.endswith("(t)"):
            nxt = label[:-3] + "(t+1)"
            if nxt not in transition.labels:
                raise ModelFileError(f"{path}: labels_transition: {label!r} has no {nxt!r}")
            temporal.append((i, transition.labels.index(nxt)))
    for i in range(n_init, n_trans):
        if any(p >= n_init for p in transition.parents[i]):
            raise ModelFileError(f"{path}: G_transition: a t+1 variable has a t+1 parent (not supported)")
    if len(sec["boundaries"]) != n_init:
        raise ModelFileError(f"{path}: section boundaries: {len(sec['boundaries'])} lines, expected {n_init}")
    bounds: list[np.ndarray | None] = []
    for i, line in enumerate(sec["boundaries"]):
        if line.strip() == "*":
            bounds.append(None)
            continue
        edges = _numbers(path, "boundaries", [line])
        if edges.size != initial.cardinality[i] + 1 or not np.all(np.isfinite(edges) & np.r_[True, np.diff(edges) > 0]):
            raise ModelFileError(
                f"{path}: section boundaries: {initial.labels[i]!r} needs {initial.cardinality[i] + 1} increasing "
                f"edges, got {edges.tolist()}"
            )
        bounds.append(edges)
    rates = _numbers(path, "resample_rates", sec["resample_rates"])
    if rates.size != n_init or not np.all((rates >= 0) & (rates <= 1)):  # NaN is no probability
        raise ModelFileError(f"{path}: section resample_rates: need {n_init} probabilities in [0, 1]")
    return EncounterModelFile(path, initial, transition, tuple(bounds), rates, tuple(temporal))
