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
2-opt on the windowed surrogate: large sets improved where the EA cannot converge.

A 2-opt move reverses a stretch of the sequence.  The surrogate is symmetric under
reversal (eq. 9 sums window costs, each the same either way round), so only the
windows that cross the two changed adjacencies change: the move's delta is the cost
of those windows after it minus before (:func:`~wism_planner.surrogate.chain_cost`),
a few cached window evaluations.  Candidates pair each target with its nearest
neighbours; don't-look bits restart only the targets around an accepted move.
"""

import numba as nb
import numpy as np

from .budget import Deadline
from .etsp import neighbour_lists, next_active, reverse_stretch, start_at_zero
from .surrogate import chain_cost, TourEstimator

# Nearest neighbours per target tried as new successors.
_NEIGHBOURS = 8
# Targets examined per kernel call (a few milliseconds), between deadline checks.
_CHUNK_STEPS = 200
# Smallest relative gain accepted (unit-radius estimate).
_MIN_GAIN = 1e-9


@nb.njit(cache=True, nogil=True, error_model='numpy')
def _fill(tour, start, count, out, at):
    """Copy ``count`` targets of the cyclic tour from position ``start`` into ``out[at:]``."""
    n = tour.shape[0]
    for k in range(count):
        out[at + k] = tour[(start + k) % n]
    return at + count


@nb.njit(cache=True, nogil=True, error_model='numpy')
def _fill_reversed(tour, last, count, out, at):
    """Copy ``count`` targets backwards from position ``last`` into ``out[at:]``."""
    n = tour.shape[0]
    for k in range(count):
        out[at + k] = tour[(last - k) % n]
    return at + count


@nb.njit(cache=True, nogil=True, error_model='numpy')
def _two_opt_delta(pts, tour, i, j, w, model, cache, work, old, new):
    """
    Return the estimate's change (unit radius, times w) of reversing positions i+1..j.

    The changed windows are those crossing (i, i+1) and (j, j+1); a short stretch
    (or a short complement) is compared as one chain around it.
    """
    n = tour.shape[0]
    # A run-time 0: a literal 0 would make numba compile _fill a second time.
    origin = int(0)
    length = (j - i) % n
    if length < 2 or n - length < 2:
        return 0.0
    if n - length < 2 * w:
        # Reversing the complement gives the same cyclic tour.
        i, j = j, i
        length = n - length
    if length < 2 * w:
        # One chain: w before i+1, the stretch, w after j.
        size = length + 2 * w
        _fill(tour, i - w + 1, size, old, origin)
        at = _fill(tour, i - w + 1, w, new, origin)
        at = _fill_reversed(tour, j, length, new, at)
        _fill(tour, j + 1, w, new, at)
        return chain_cost(pts, new, size, n, model, cache, work) - \
            chain_cost(pts, old, size, n, model, cache, work)
    size = 2 * w
    delta = 0.0
    # Around (i, i+1): ... t[i-w+1..i], then t[j], t[j-1], ...
    _fill(tour, i - w + 1, size, old, origin)
    at = _fill(tour, i - w + 1, w, new, origin)
    _fill_reversed(tour, j, w, new, at)
    delta += chain_cost(pts, new, size, n, model, cache, work) - \
        chain_cost(pts, old, size, n, model, cache, work)
    # Around (j, j+1): ... t[i+w], ..., t[i+1], then t[j+1..j+w].
    _fill(tour, j - w + 1, size, old, origin)
    at = _fill_reversed(tour, i + w, w, new, origin)
    _fill(tour, j + 1, w, new, at)
    delta += chain_cost(pts, new, size, n, model, cache, work) - \
        chain_cost(pts, old, size, n, model, cache, work)
    return delta


@nb.njit(cache=True, nogil=True, error_model='numpy')
def _improve(pts, tour, pos, neighbours, active, cursor, max_steps, w, model, cache, work,
             old, new, moves):
    """
    Apply improving 2-opt moves from active targets; True once none is active.

    ``moves[0]`` counts the moves made.

    For target a at position i and a neighbour c at position j, two moves make c
    adjacent to a: reversing i+1..j (c follows a) and j..i-1 (c precedes a).
    """
    n = tour.shape[0]
    for _ in range(max_steps):
        a = next_active(active, cursor)
        if a < 0:
            return True
        improved = False
        for m in range(neighbours.shape[1]):
            c = neighbours[a, m]
            i = pos[a]
            j = pos[c]
            for side in range(2):
                first, last = (i, j) if side == 0 else ((j - 1) % n, (i - 1) % n)
                delta = _two_opt_delta(pts, tour, first, last, w, model, cache, work, old,
                                       new)
                if delta < -_MIN_GAIN:
                    reverse_stretch(tour, pos, (first + 1) % n, last)
                    moves[0] += 1
                    # Every target whose windows changed may have an improving move now:
                    # those within w positions of the two new adjacencies.
                    for boundary in (first, last):
                        for k in range(-w + 1, w + 1):
                            active[tour[(boundary + k) % n]] = True
                    improved = True
                    break
            if improved:
                break
        if not improved:
            active[a] = False
    return False


def surrogate_two_opt(estimator: TourEstimator, sequence,
                      deadline: Deadline | None = None) -> np.ndarray:
    """
    Return ``sequence`` improved by 2-opt on the surrogate estimate, starting at 0.

    Runs until no move lowers the estimate or ``deadline`` expires (the sequence is
    valid at every moment).  Sets of fewer than 4 w + 2 targets are returned as they
    are (their moves overlap every window; the EA handles them).
    """
    tour = np.array(sequence, dtype=np.int64)
    n = len(tour)
    w = estimator.window_size
    if n < 4 * w + 2:
        return start_at_zero(tour)
    pts, model, cache, work = estimator.kernel_arguments()
    pos = np.empty(n, dtype=np.int64)
    pos[tour] = np.arange(n)
    neighbours = neighbour_lists(np.ascontiguousarray(estimator.points), _NEIGHBOURS)
    active = np.ones(n, dtype=np.bool_)
    cursor = np.zeros(1, dtype=np.int64)
    old = np.empty(4 * w + 2, dtype=np.int64)
    new = np.empty(4 * w + 2, dtype=np.int64)
    moves = np.zeros(1, dtype=np.int64)
    swept_at = 0
    deadline = deadline or Deadline()
    while not deadline.expired():
        if _improve(pts, tour, pos, neighbours, active, cursor, _CHUNK_STEPS, w, model, cache,
                    work, old, new, moves):
            # Deactivated targets only come back when windows near them change, but a
            # move also changes with its neighbour's windows: sweep all until one
            # whole sweep makes no move.
            if moves[0] == swept_at:
                break
            swept_at = moves[0]
            active[:] = True
    return start_at_zero(tour)
