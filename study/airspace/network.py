"""Sampling a discrete Bayesian network from its counts plus a Dirichlet prior, with evidence on a few variables.

Prior (``PRIOR_PSEUDO_COUNT``): every (value, parent configuration) cell gets one pseudo-count, so a variable's
probability is (N_ijk + 1) / (N_ij + r_i). This is the convention of MIT LL's own sampler ``em_sample.m``
(its local ``bn_dirichlet_prior`` is ``ones(r, q)``), which the published tracks were made with; the alternative in
their library, the BDeu "dbe" prior 1 / (r_i q_i), is offered as ``prior="dbe"``. With hundreds of millions of
counts the two differ only in parent configurations never seen in the data, where the unit prior gives a uniform
draw (the data say nothing there) and "dbe" does the same with far less weight on the counts' neighbours.

Evidence: a user conditions on a few early variables (airspace class, altitude layer). Ancestral sampling with
evidence clamped would be wrong when an evidence variable has an unobserved parent (the geographic domain G is a
parent of A), so the smallest parent-closed set containing the evidence is enumerated, its joint is computed from
the tables, restricted to the evidence and sampled exactly; the rest is sampled ancestrally.
"""

from __future__ import annotations

import itertools

import numpy as np

from study.airspace.model_file import Network

PRIOR_PSEUDO_COUNT = 1.0
PRIORS = ("unit", "dbe")
MAX_ENUMERATED_CONFIGS = 100_000


def probability_tables(net: Network, prior: str = "unit") -> tuple[np.ndarray | None, ...]:
    """Per variable, a (q_i, r_i) array of P(value | parent configuration); None where the file has no counts."""
    if prior not in PRIORS:
        raise ValueError(f"prior must be one of {', '.join(PRIORS)}, got {prior!r}")
    tables: list[np.ndarray | None] = []
    for counts in net.counts:
        if counts is None:
            tables.append(None)
            continue
        r, q = counts.shape
        alpha = PRIOR_PSEUDO_COUNT if prior == "unit" else 1.0 / (r * q)
        a = counts.T + alpha
        tables.append(a / a.sum(axis=1, keepdims=True))
    return tuple(tables)


class NetworkSampler:
    """Draws states of one network; values are 0-based bin indices."""

    def __init__(self, net: Network, prior: str = "unit"):
        self.net = net
        self.tables = probability_tables(net, prior)
        self.cumulative = tuple(None if t is None else np.cumsum(t, axis=1) for t in self.tables)
        self.order = net.order()
        self._posteriors: dict[tuple, tuple[list[tuple[int, ...]], np.ndarray, list[int]]] = {}

    def draw(self, i: int, state: np.ndarray, rng: np.random.Generator) -> int:
        """One value of variable i given its parents' values in ``state``."""
        cum = self.cumulative[i][self.net.config_index(i, state)]
        return int(min(np.searchsorted(cum, rng.random() * cum[-1], side="right"), cum.size - 1))

    def sample(self, rng: np.random.Generator, evidence: dict[int, int] | None = None) -> np.ndarray:
        """A full state of the network (every variable with counts), ``evidence`` = {variable: value} fixed."""
        n = len(self.net.labels)
        state = np.zeros(n, dtype=int)
        evidence = dict(evidence or {})
        for i, v in evidence.items():
            if not 0 <= v < self.net.cardinality[i]:
                raise ValueError(f"{self.net.labels[i]} = {v + 1} outside 1-{self.net.cardinality[i]}")
        fixed = self._enumerate_evidence(state, evidence, rng) if evidence else set()
        for i in self.order:
            if i not in fixed and self.tables[i] is not None:
                state[i] = self.draw(i, state, rng)
        return state

    def ancestors(self, variables) -> list[int]:
        """``variables`` and all their ancestors, in topological order."""
        need = set(variables)
        stack = list(need)
        while stack:
            for p in self.net.parents[stack.pop()]:
                if p not in need:
                    need.add(p)
                    stack.append(p)
        return [i for i in self.order if i in need]

    def joint(self, variables: list[int]) -> tuple[list[tuple[int, ...]], np.ndarray]:
        """Every configuration of a parent-closed set of ``variables`` (topological order) and its probability."""
        cards = [int(self.net.cardinality[i]) for i in variables]
        if int(np.prod(cards)) > MAX_ENUMERATED_CONFIGS:
            raise ValueError("evidence too deep in the network to enumerate")
        configs = list(itertools.product(*(range(c) for c in cards)))
        probs = np.empty(len(configs))
        state = np.zeros(len(self.net.labels), dtype=int)
        for k, values in enumerate(configs):
            state[variables] = values
            p = 1.0
            for i in variables:
                p *= self.tables[i][self.net.config_index(i, state), state[i]]
            probs[k] = p
        return configs, probs

    def _enumerate_evidence(self, state: np.ndarray, evidence: dict[int, int], rng: np.random.Generator) -> set[int]:
        key = tuple(sorted(evidence.items()))
        if key not in self._posteriors:  # the joint restricted to the evidence, computed once per evidence
            variables = self.ancestors(evidence)
            configs, probs = self.joint(variables)
            pos = {v: k for k, v in enumerate(variables)}
            keep = np.array([all(c[pos[i]] == v for i, v in evidence.items()) for c in configs])
            probs = np.where(keep, probs, 0.0)
            self._posteriors[key] = (configs, np.cumsum(probs / probs.sum()), variables)
        configs, cum, variables = self._posteriors[key]
        k = int(min(np.searchsorted(cum, rng.random() * cum[-1], side="right"), len(configs) - 1))
        state[variables] = configs[k]
        return set(variables)
