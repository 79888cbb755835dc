# Copyright 2026 The wism_planner authors
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.

"""
Small sets solved exactly: every sequence bounded from below, the survivors refined.

A branch and bound over the visiting sequences of a :class:`~wism_planner.problem.Problem`
of at most :data:`MAX_TARGETS` targets.  Each location's allowed headings are split into
:data:`PIECES` intervals and every ordered pair of locations gets its Dubins Interval
Problem (DIP) bounds, the lower bound of IRIS at that resolution; a depth-first search
over sequences carries the shortest walk over those bounds (one dynamic-programming row
per heading interval of the path's first location when the path is closed) plus the
cheapest leg into every location not placed yet, and drops a branch once that bound
shows it cannot beat the best path by more than ``gap_tolerance``.  The sequences left
are refined by IRIS best first: the one of the lowest bound so far by one resolution at
a time, until every bound is within ``gap_tolerance`` of the best path, which is then
optimal to that tolerance (its lower bound holds for every sequence).
"""

from dataclasses import dataclass
import heapq
import math

import numba as nb
import numpy as np

from .budget import Deadline, StopReason
from .dtp import IrisRefinement
from .dubins import TWO_PI
from .intervals import dip_kernel
from .problem import Problem

#: Targets (after merging duplicates) up to which a plan is solved exactly.
MAX_TARGETS = 8
#: Intervals per location's allowed headings in the bound of the search over sequences.
PIECES = 16
#: The finest IRIS resolution the sequences are refined to at least: 1024 left 7 of 54
#: random 8-target sets (d = 0.1 to 2; closed, open, from a start) short of a gap of 1e-3,
#: this none, in the same time.
MIN_K_MAX = 4096
_ROUNDING = 1e-12


@dataclass(frozen=True)
class ExactResult:
    """
    The best path found and a lower bound that holds for every sequence.

    ``sequence`` (targets' order) and ``headings`` (sequence order, rad), ``cost`` (m),
    ``lower_bound`` (m, over all sequences); ``stop_reason`` is ``OPTIMAL`` once the
    gap between them is at most the tolerance, else ``K_MAX`` (IRIS could not close a
    sequence's gap at ``k_max``), ``TIME_LIMIT`` or ``CANCELLED``; ``sequences`` counts
    the sequences bounded at full length and ``refined`` those IRIS refined.
    """

    sequence: np.ndarray
    headings: np.ndarray
    cost: float
    lower_bound: float
    stop_reason: StopReason
    sequences: int
    refined: int


@nb.njit(cache=True, nogil=True, error_model='numpy')
def _pieces(bounds, pieces):
    """Split each location's allowed headings (low, width) into ``pieces`` intervals."""
    m = bounds.shape[0]
    starts = np.zeros((m, pieces))
    widths = np.zeros((m, pieces))
    counts = np.ones(m, dtype=np.int64)
    for i in range(m):
        width = min(bounds[i, 1], TWO_PI)
        if width > 0.0:
            counts[i] = pieces
        step = width / counts[i]
        for a in range(counts[i]):
            starts[i, a] = (bounds[i, 0] + a * step) % TWO_PI
            widths[i, a] = step
    return starts, widths, counts


@nb.njit(cache=True, nogil=True, error_model='numpy')
def _bound_table(points, starts, widths, counts):
    """DIP lengths (unit radius) of every ordered pair of locations' intervals."""
    m, pieces = starts.shape
    table = np.full((m, pieces, m, pieces), np.inf)
    for i in range(m):
        for j in range(m):
            if i == j:
                continue
            for a in range(counts[i]):
                for b in range(counts[j]):
                    table[i, a, j, b] = dip_kernel(
                        points[i, 0], points[i, 1], starts[i, a], widths[i, a],
                        points[j, 0], points[j, 1], starts[j, b], widths[j, b])[0]
    return table


@nb.njit(cache=True, nogil=True, error_model='numpy')
def _extend(table, counts, walk, rows, last, nxt, out):
    """``out`` = the walk's rows extended by the leg last -> nxt; returns its minimum."""
    best = np.inf
    for r in range(rows):
        for c in range(counts[nxt]):
            value = np.inf
            for b in range(counts[last]):
                candidate = walk[r, b] + table[last, b, nxt, c]
                if candidate < value:
                    value = candidate
            out[r, c] = value
            if value < best:
                best = value
    return best


@nb.njit(cache=True, nogil=True, error_model='numpy')
def bound_sequences(table, counts, n, start, end, closed, mirror, cutoff, capacity):
    """
    Every sequence of targets 0..n-1 whose bound (unit radius) is below ``cutoff``.

    ``table`` and ``counts`` from :func:`_bound_table` over the locations: the targets,
    then the start pose (index ``start``, or -1 for none) and the end pose (``end`` or
    -1).  A closed path without a start begins at target 0; ``mirror`` keeps one of each
    sequence and its reversal.  Returns (sequences (count, n), their bounds, count).
    """
    pieces = table.shape[1]
    m = table.shape[0]
    first = start if start >= 0 else (0 if closed else -1)
    rows = counts[first] if closed else 1
    # Cheapest leg into each location from any other (its interval pairs included).
    into = np.full(m, np.inf)
    for j in range(m):
        for i in range(m):
            if i != j and i != end:
                for a in range(counts[i]):
                    for b in range(counts[j]):
                        into[j] = min(into[j], table[i, a, j, b])
    tail = 0.0
    if end >= 0:
        tail = into[end]
    elif closed:
        tail = into[first]
    walks = np.full((n + 1, rows, pieces), np.inf)
    rest = np.zeros(n + 1)
    order = np.zeros(n, dtype=np.int64)
    used = np.zeros(n, dtype=np.bool_)
    next_try = np.zeros(n + 1, dtype=np.int64)
    sequences = np.zeros((capacity, n), dtype=np.int64)
    values = np.zeros(capacity)
    count = 0
    depth = 0
    for t in range(n):
        rest[0] += into[t]
    if start >= 0:
        walks[0, 0, 0] = 0.0
    elif closed:
        # The tour begins at target 0: one row per interval of its heading.
        for a in range(counts[0]):
            walks[1, a, a] = 0.0
        order[0] = 0
        used[0] = True
        rest[1] = rest[0] - into[0]
        depth = 1
    top = depth
    next_try[depth] = 0
    while True:
        if depth == n:
            last = order[n - 1]
            total = np.inf
            for r in range(rows):
                for b in range(counts[last]):
                    if end >= 0:
                        leg = table[last, b, end, 0]
                    elif closed:
                        leg = table[last, b, first, r]
                    else:
                        leg = 0.0
                    total = min(total, walks[n, r, b] + leg)
            if total < cutoff and not (mirror and n >= 3 and order[1] > order[n - 1]):
                sequences[count] = order
                values[count] = total
                count += 1
            depth -= 1
            used[order[depth]] = False
            continue
        t = next_try[depth]
        while t < n and used[t]:
            t += 1
        if t >= n:
            if depth == top:
                break
            depth -= 1
            used[order[depth]] = False
            continue
        next_try[depth] = t + 1
        if depth == 0 and start < 0:
            # An open path without a start begins at any target, any heading.
            walks[1, 0, :] = np.inf
            walks[1, 0, :counts[t]] = 0.0
            low = 0.0
        else:
            last = order[depth - 1] if depth > 0 else start
            low = _extend(table, counts, walks[depth], rows, last, t, walks[depth + 1])
        rest[depth + 1] = rest[depth] - into[t]
        if low + rest[depth + 1] + tail >= cutoff:
            continue
        order[depth] = t
        used[t] = True
        depth += 1
        next_try[depth] = 0
    return sequences[:count].copy(), values[:count].copy(), count


def _capacity(n: int, closed_from_target: bool) -> int:
    """Return how many sequences the search can meet at full length."""
    return math.factorial(n - 1 if closed_from_target else n)


def solve_exact(problem: Problem, deadline: Deadline, *, upper_bound: float = math.inf,
                k_max: int = 1024, gap_tolerance: float = 1e-3,
                pieces: int = PIECES, on_path=None) -> ExactResult:
    """
    Solve ``problem`` (at most :data:`MAX_TARGETS` targets) over every sequence.

    :param upper_bound: the length (m) of a known path: sequences that cannot beat it
        are dropped at once.
    :param k_max: IRIS's finest resolution for the sequences left (at least
        :data:`MIN_K_MAX`).
    :param gap_tolerance: the proof's tolerance, (cost - lower bound) / cost.
    :param on_path: called with (sequence, headings, cost, lower bound) of every
        shorter path found.
    :return: the best path found (none if no sequence beat ``upper_bound``: sequence
        None, cost inf) and the lower bound over all sequences.
    :raises ValueError: if the problem has more than :data:`MAX_TARGETS` targets.
    """
    n = problem.n
    if n > MAX_TARGETS:
        raise ValueError(f'problem must have at most {MAX_TARGETS} targets; got {n}')
    r = problem.turning_radius
    # The locations: targets, then the start and end poses (the path's chain, reordered).
    chain_points, chain_intervals, _, first = problem.chain(np.arange(n))
    order = list(range(first, first + n))
    start = end = -1
    if problem.start is not None:
        start = len(order)
        order.append(0)
    if problem.end_pose is not None:
        end = len(order)
        order.append(len(chain_points) - 1)
    unit = np.ascontiguousarray(chain_points[order] / r)
    starts, widths, counts = _pieces(np.ascontiguousarray(chain_intervals[order]), int(pieces))
    table = _bound_table(unit, starts, widths, counts)
    closed = problem.closed
    from_target = closed and start < 0
    # A closed tour and its reversal (headings turned by pi) are as long when every
    # heading is free.
    mirror = from_target and problem.heading_intervals is None
    best_cost = float(upper_bound)
    cutoff = best_cost * (1.0 - gap_tolerance)
    sequences, values, count = bound_sequences(
        table, counts, n, start, end, closed, mirror, cutoff / r, _capacity(n, from_target))
    values = values * r
    # Best first: the sequence of the lowest bound so far is refined by one IRIS
    # resolution, until every bound is within the tolerance of the best path.  A
    # sequence that comes close to the best is refined only as far as it must be to be
    # ruled out (IRIS on each in turn refined every shorter path found on the way to its
    # own gap: 6 targets, 4 of 6 sequences to resolution 1024-2048).
    heap = [(float(values[k]), k) for k in range(count)]
    heapq.heapify(heap)
    refinements = {}
    exhausted = []
    best = (None, None)
    reason = StopReason.OPTIMAL
    k_max = max(int(k_max), MIN_K_MAX)
    while heap and heap[0][0] < best_cost * (1.0 - gap_tolerance):
        if deadline.expired():
            reason = StopReason.CANCELLED if deadline.cancelled() else StopReason.TIME_LIMIT
            break
        value, index = heapq.heappop(heap)
        if index not in refinements:
            chain_points, chain_intervals, _, first = problem.chain(sequences[index])
            refinements[index] = first, IrisRefinement(
                np.ascontiguousarray(chain_points / r), closed, k_max, gap_tolerance,
                chain_intervals)
        first, refinement = refinements[index]
        late = refinement.refine(best_cost * (1.0 - gap_tolerance) / r, deadline.end)
        cost = refinement.cost * r
        value = max(value, min(refinement.lower, refinement.cost) * r)
        if cost < best_cost:
            best_cost = cost
            best = (sequences[index].copy(),
                    np.mod(refinement.headings[first:first + n], TWO_PI))
            if on_path is not None:
                on_path(*best, cost, value)
        if refinement.done and value < best_cost * (1.0 - gap_tolerance):
            exhausted.append(value)  # k_max or the gap reached: it can rise no more
        else:
            heapq.heappush(heap, (value, index))
        if late:
            reason = StopReason.CANCELLED if deadline.cancelled() else StopReason.TIME_LIMIT
            break
    # The proven bounds: of the sequences dropped by the first cutoff, of those left.
    lower_bound = min([cutoff, best_cost, *exhausted, *(value for value, _ in heap)])
    refined = len(refinements)
    # Proven once no bound is below the tolerance (up to the rounding of the unit radius).
    if reason == StopReason.OPTIMAL and \
            lower_bound < best_cost * (1.0 - gap_tolerance) * (1.0 - _ROUNDING):
        reason = StopReason.K_MAX
    return ExactResult(sequence=best[0], headings=best[1], cost=best_cost,
                       lower_bound=lower_bound, stop_reason=reason, sequences=int(count),
                       refined=refined)
