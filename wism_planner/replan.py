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
Replanning: an earlier tour (or a visiting order) as the start of a plan.

An earlier tour's targets are matched to the new ones by position; its order, less the
targets that left, with the new targets inserted where they cost the least true Dubins
length, seeds the plan (:func:`~wism_planner.solver.plan_tour`'s ``initial``).
"""

import math

import numpy as np

from .baselines import bisector_headings
from .dubins import dubins_lengths, TWO_PI
from .validation import check_points, check_sequence

#: Targets of an earlier tour and of the new set are the same when they lie within this
#: many metres of each other.
MATCH_TOLERANCE = 1e-6
# Headings tried per circle for an inserted target.
_INSERT_HEADINGS = 8
# A replan inserts at most this many new targets, or half of them, into the earlier tour;
# each insertion costs O(n) Dubins lengths, and a set mostly new is better planned fresh.
_INSERT_MAX = 10


def seedable(shared: int, n: int) -> bool:
    """Return whether a set of ``n`` targets, ``shared`` of them known, starts from the tour."""
    return shared > 0 and n - shared <= max(_INSERT_MAX, n // 2)


def match_targets(old_points, new_points, tolerance: float = MATCH_TOLERANCE) -> np.ndarray:
    """
    Return for each old target the index of the new one at its position, or -1.

    Positions match within ``tolerance`` metres (each coordinate); every new target is
    matched at most once, duplicates in input order.
    """
    old = check_points(old_points, "the initial tour's targets")
    new = check_points(new_points)
    cells = {}
    for index, (x, y) in enumerate(new):
        cells.setdefault((math.floor(x / tolerance), math.floor(y / tolerance)), []).append(
            index)
    taken = np.zeros(len(new), dtype=bool)
    matches = np.full(len(old), -1, dtype=np.int64)
    for k, (x, y) in enumerate(old):
        cx, cy = math.floor(x / tolerance), math.floor(y / tolerance)
        for dx in (-1, 0, 1):
            for dy in (-1, 0, 1):
                for index in cells.get((cx + dx, cy + dy), ()):
                    if not taken[index] and abs(new[index, 0] - x) <= tolerance and \
                            abs(new[index, 1] - y) <= tolerance and matches[k] < 0:
                        matches[k] = index
                        taken[index] = True
    return matches


def initial_order(problem, initial):
    """
    Return (order, headings, matched) of ``initial`` for ``problem``'s targets.

    ``initial`` is a :class:`~wism_planner.tour.Tour` (or its ``to_dict`` record, which
    holds its targets), whose visiting order is matched by position
    (:func:`match_targets`), or a permutation of the new targets' indices.  ``order``
    lists the new indices it covers, ``headings`` (rad) the earlier tour's there (chord
    bisectors for a bare order); ``matched`` counts them.

    :raises ValueError: naming ``initial`` when it is none of these.
    """
    if isinstance(initial, dict):
        try:
            points = np.asarray(initial['targets'], dtype=np.float64)
            sequence = np.asarray(initial['sequence'])
            headings = np.asarray(initial['headings'], dtype=np.float64)
        except (KeyError, TypeError, ValueError) as error:
            raise ValueError(f'initial must be a Tour, its to_dict record (targets, sequence, '
                             f'headings) or a permutation of the targets; got a record '
                             f'without {error}') from None
    elif hasattr(initial, 'sequence') and hasattr(initial, 'points'):
        points, sequence, headings = initial.points, initial.sequence, initial.headings
    else:
        try:
            order = check_sequence(initial, problem.n)
        except ValueError as error:
            raise ValueError(f'initial must be a Tour or a permutation of range('
                             f'{problem.n}): {error}') from None
        return order, bisector_headings(problem.points, order), problem.n
    sequence = check_sequence(sequence, len(points))
    if headings.shape != sequence.shape or not np.all(np.isfinite(headings)):
        raise ValueError('initial must hold one finite heading per visited target')
    matches = match_targets(np.asarray(points)[sequence], problem.points)
    kept = matches >= 0
    return matches[kept], headings[kept], int(kept.sum())


def insert_missing(problem, order, headings):
    """
    Return ``order`` completed by every missing target at its cheapest place.

    Each missing target (input order) goes where it lengthens the path the least, with
    the best of a few headings (in its interval); the true Dubins lengths of the path's
    legs decide, the poses included.  Returns (sequence, headings).
    """
    order = [int(t) for t in order]
    heads = [float(h) for h in headings]
    present = np.zeros(problem.n, dtype=bool)
    present[order] = True
    r = problem.turning_radius
    samples = TWO_PI * np.arange(_INSERT_HEADINGS) / _INSERT_HEADINGS
    for target in np.flatnonzero(~present):
        trials = problem.clamp(np.full(len(samples), target), samples)
        if not order:
            order, heads = [int(target)], [float(trials[0])]
            continue
        points, _, chain_headings, first = problem.chain(order, heads)
        states = np.column_stack([points, chain_headings])
        m = len(states)
        # Legs (a, b) the target may split; None stands for an open end.
        legs = [(k, k + 1) for k in range(m - 1)]
        if problem.closed:
            legs.append((m - 1, 0))
        if not problem.closed and problem.start is None:
            legs.append((None, 0))
        if not problem.closed and problem.end_pose is None:
            legs.append((m - 1, None))
        here = np.column_stack([np.full(len(trials), problem.points[target, 0]),
                                np.full(len(trials), problem.points[target, 1]), trials])
        best = (math.inf, 0, 0.0)
        for a, b in legs:
            cost = np.zeros(len(trials))
            if a is not None:
                cost += dubins_lengths(np.tile(states[a], (len(trials), 1)), here, r)
            if b is not None:
                cost += dubins_lengths(here, np.tile(states[b], (len(trials), 1)), r)
            if a is not None and b is not None:
                cost -= dubins_lengths(states[a:a + 1], states[b:b + 1], r)[0]
            pick = int(np.argmin(cost))
            if cost[pick] < best[0]:
                # The target goes after chain location a (before the first one if None).
                position = 0 if a is None else min(max(a + 1 - first, 0), len(order))
                best = (cost[pick], position, float(trials[pick]))
        _, position, heading = best
        order.insert(position, int(target))
        heads.insert(position, heading)
    return np.array(order, dtype=np.int64), np.array(heads, dtype=np.float64)
