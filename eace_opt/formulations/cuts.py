"""Valid inequalities of the GSEC model beyond the GSECs: parity (2-matching) and cover cuts.

Both separators are pure functions of a support graph and a point, like
:mod:`eace_opt.formulations.separation`:

* :func:`parity_cuts` — the 2-matching (blossom) inequalities in their parity form
  ``x(T) - x(δ(H) \\ T) <= |T| - 1`` for a handle ``H`` and an odd set of teeth
  ``T ⊆ δ(H)`` of edges with upper bound 1. Valid for every integer point that satisfies the
  degree equations ``x(δ(v)) = 2 y_v``: summing them over ``H`` gives
  ``x(δ(H)) = 2 (y(H) - x(E(H)))``, an even number, so when all ``|T|`` (odd) teeth are used
  another edge of ``δ(H)`` is used too. The dummy ``t–s`` edge of an open path is an edge
  like any other here (the path plus it is a cycle), so the cuts hold for paths and tours.
  Handles are the connected components of the edges with fractional value (the classic
  heuristic of Padberg & Hong 1980, used for the OP by Fischetti, Salazar-González & Toth
  1998 and Kobeaga, Merino & Lozano); for each handle the best odd tooth set is exact.
* :func:`cover_cuts` — budget cover inequalities on node triples: three nodes ``i, j, k``
  such that even the shortest start → end walk through all three (in any order, on the
  shortest-path distances ``d*``) exceeds the budget cannot all be visited,
  ``y_i + y_j + y_k <= 2``. (Pairs are the conflict rows the model has from the start.)
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np

from eace_opt.formulations.separation import support_components

__all__ = [
    "CoverCut",
    "ParityCut",
    "cover_cuts",
    "min_walk_through_triples",
    "parity_cuts",
    "parity_violation",
]


@dataclass(frozen=True)
class ParityCut:
    """``x(teeth) - x(others) <= len(teeth) - 1``: ``teeth`` and ``others`` split ``δ(handle)``.

    ``violation`` is the left side minus the right side at the separated point (> 0).
    """

    handle: tuple[int, ...]
    teeth: tuple[int, ...]
    others: tuple[int, ...]
    violation: float


@dataclass(frozen=True)
class CoverCut:
    """``sum(y[nodes]) <= len(nodes) - 1``; ``violation`` at the separated point (> 0)."""

    nodes: tuple[int, ...]
    violation: float


def parity_violation(x: np.ndarray, teeth: np.ndarray, others: np.ndarray) -> float:
    """``x(T) - x(δ(H) \\ T) - (|T| - 1)`` for teeth ``T`` and the other crossing edges."""
    return float(x[teeth].sum() - x[others].sum() - (teeth.size - 1))


def _best_teeth(x: np.ndarray, crossing: np.ndarray, eligible: np.ndarray) -> np.ndarray | None:
    """The odd tooth set of ``crossing`` with the largest violation (None when none exists).

    Each eligible edge is a tooth when ``x_e > 1/2`` (it adds ``x_e - 1`` instead of
    ``-x_e``); an even count is fixed by the one flip that costs least.
    """
    ok = eligible[crossing]
    cand = crossing[ok]
    if cand.size == 0:
        return None
    xc = x[cand]
    tooth = xc > 0.5
    if tooth.sum() % 2 == 0:
        flip = int(np.argmin(np.abs(2.0 * xc - 1.0)))
        tooth[flip] = ~tooth[flip]
    return cand[tooth]


def parity_cuts(
    num_nodes: int,
    tails: np.ndarray,
    heads: np.ndarray,
    x: np.ndarray,
    eligible: np.ndarray,
    *,
    tol: float = 1e-6,
    max_cuts: int | None = None,
) -> list[ParityCut]:
    """Violated parity (2-matching) inequalities at ``x``, most violated first.

    ``eligible[e]`` says whether edge ``e`` may be a tooth (its upper bound is 1). Handles
    are the components (of two or more nodes) of the graph of edges with
    ``tol < x_e < 1 - tol``; a cut is returned when its violation exceeds ``tol``.
    """
    tails, heads = np.asarray(tails, int), np.asarray(heads, int)
    x, eligible = np.asarray(x, float), np.asarray(eligible, bool)
    frac = (x > tol) & (x < 1.0 - tol)
    if not frac.any():
        return []
    labels = support_components(num_nodes, tails, heads, np.where(frac, 1.0, 0.0), tol=0.5)
    on_frac = np.zeros(num_nodes, dtype=bool)
    on_frac[tails[frac]] = on_frac[heads[frac]] = True
    cuts: list[ParityCut] = []
    for lab in np.unique(labels[on_frac]):
        inside = labels == lab
        crossing = np.flatnonzero(inside[tails] != inside[heads])
        teeth = _best_teeth(x, crossing, eligible)
        if teeth is None:
            continue
        others = np.setdiff1d(crossing, teeth)
        viol = parity_violation(x, teeth, others)
        if viol > tol:
            cuts.append(
                ParityCut(
                    tuple(int(v) for v in np.flatnonzero(inside)),
                    tuple(int(e) for e in teeth),
                    tuple(int(e) for e in others),
                    viol,
                )
            )
    cuts.sort(key=lambda c: -c.violation)
    return cuts if max_cuts is None else cuts[:max_cuts]


def min_walk_through_triples(
    triples: np.ndarray, ds: np.ndarray, dt: np.ndarray, sp: np.ndarray
) -> np.ndarray:
    """Length of the shortest walk ``start → a → b → c → end`` over the six orders of every
    triple (rows of ``triples``), on ``ds = d*(start, ·)``, ``dt = d*(·, end)``, ``sp = d*``."""
    best = np.full(triples.shape[0], np.inf)
    for a, b, c in itertools.permutations(range(3)):
        u, v, w = triples[:, a], triples[:, b], triples[:, c]
        best = np.minimum(best, ds[u] + sp[u, v] + sp[v, w] + dt[w])
    return best


def cover_cuts(
    y: np.ndarray,
    candidates: np.ndarray,
    ds: np.ndarray,
    dt: np.ndarray,
    sp: np.ndarray,
    slack: float,
    *,
    tol: float = 1e-6,
    max_nodes: int = 60,
    max_cuts: int | None = None,
) -> list[CoverCut]:
    """Violated triple covers ``y_i + y_j + y_k <= 2`` among ``candidates`` (node indices).

    Only the ``max_nodes`` candidates with the largest ``y`` are combined; a triple is cut
    when ``y`` sums above ``2 + tol`` and no walk through it fits ``slack`` (the budget with
    its tolerance). Most violated first.
    """
    y = np.asarray(y, float)
    cand = np.asarray(candidates, int)
    cand = cand[y[cand] > tol]
    cand = cand[np.argsort(-y[cand], kind="stable")][:max_nodes]
    if cand.size < 3:
        return []
    triples = cand[np.array(list(itertools.combinations(range(cand.size), 3)), dtype=int)]
    total = y[triples].sum(axis=1)
    hot = total > 2.0 + tol
    triples, total = triples[hot], total[hot]
    if not triples.size:
        return []
    too_long = min_walk_through_triples(triples, ds, dt, sp) > slack
    order = np.argsort(-total[too_long], kind="stable")
    picked = triples[too_long][order]
    viol = total[too_long][order] - 2.0
    cuts = [
        CoverCut(tuple(int(v) for v in sorted(t)), float(v))
        for t, v in zip(picked, viol, strict=True)
    ]
    return cuts if max_cuts is None else cuts[:max_cuts]
