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
The Dubins Touring Problem (DTP): best headings for a given visiting sequence.

``solve_dtp`` implements IRIS, the iteratively-refined informed sampling of Faigl et
al. (ECMR 2017): every location holds a list of heading intervals that partition the
circle; the lower bound is the shortest closed walk that picks one interval per
location with Dubins Interval Problem (DIP) edge costs; the intervals that the
lower-bound tour selects are split until it selects only intervals at the current
resolution, which then doubles up to ``k_max``.  Feasible tours come from a dynamic
program over the interval bounds and the lower-bound headings, followed by a local
heading polish.  It is anytime: it stops on the gap, on ``k_max`` or on the time limit
and returns the best feasible tour found with its lower bound.  Without a clock (no time
limit, no ``should_stop``) the same loop runs in numba (:func:`iris_kernel`), as it does
for the many small windows the windowed costs and the training labels solve.
"""

import ctypes
from dataclasses import dataclass
import sys
import time

from llvmlite import ir
import numba as nb
from numba.core import cgutils
from numba.extending import intrinsic
import numpy as np

from .budget import StopReason
from .dubins import (_atan2, _mod2pi, _sincos, _wrap_pi, batch_lengths, check_turning_radius,
                     chord_frame, chord_length, dubins_length_kernel,
                     relative_sincos, sample_legs, TWO_PI)
from .intervals import dip_kernel
from .validation import (check_heading_intervals, check_options, check_points, check_sequence,
                         Interval, option)

# An interval counts as at the resolution when its width is within this factor of it.
_WIDTH_SLACK = 1.0 + 1e-9
# Smallest heading step of the local polish (radians).  Near an optimum a heading
# error e lengthens a leg by O(e^2): 1e-5 leaves ~1e-10, and 1e-7 took 30 % more steps.
_POLISH_MIN_STEP = 1e-5
# The upper bound's work in units of one candidate pair (a Dubins length and its share
# of the dynamic program): the polish costs about this many per target, and a first
# guess of the seconds per unit (later ones use the rate measured in the run).  The
# first upper bound measured 0.9-2.1e-8 s a unit (n = 25 to 5000, d = 0.1 to 100); a
# guess of 6e-8 skipped it in a 10 ms share at n = 100 (1.8 ms), leaving the tour on
# its first headings at twice the length.
_POLISH_UNITS_PER_TARGET = 1000
_UPPER_BOUND_SECONDS_PER_UNIT = 2.5e-8
# Predictions from a measured rate are taken this much longer (the rate grows with the
# number of intervals; an upper bound's more, and it cannot be cut).
_PREDICTION_SAFETY = 1.1
_UPPER_BOUND_SAFETY = 1.3
# A lower-bound iteration's work, in units of one step of its shortest walk: a DIP for
# every dirty interval pair (worth this many steps) and the walk over all pairs, once
# per state of its starting location; a first guess of the seconds per unit (later
# ones use the measured rate).  At n = 500 a DIP takes about 0.5 us, a step 2-3 ns.
_DIP_UNITS = 200
_LOWER_BOUND_SECONDS_PER_UNIT = 3e-9
# Sweeps over all headings per polish step size.
_POLISH_SWEEPS = 3
# Upper-bound candidates per location besides two per interval (bound, midpoint): the
# lower bound's arrival and departure headings and the three leg headings.
_FIXED_CANDIDATES = 5
_NO_HEADINGS = np.zeros(0)
# Intervals a location has room for at first (doubled when full).
_INITIAL_ROWS = 8


@dataclass(frozen=True)
class DTPSolution:
    """
    A solved Dubins Touring Problem.

    ``headings[i]`` (radians, in [0, 2*pi)) is the heading at ``points[sequence[i]]``;
    ``cost`` is the length (m) of the feasible tour with those headings (open tours
    omit the closing maneuver) and ``lower_bound`` a proven lower bound on the optimum.
    """

    sequence: np.ndarray
    headings: np.ndarray
    cost: float
    lower_bound: float
    gap: float
    closed: bool
    turning_radius: float
    intervals: int
    max_intervals: int
    resolution: int
    iterations: int
    elapsed: float
    stop_reason: StopReason

    def summary(self) -> str:
        """One line with the cost, lower bound and gap."""
        return (f'cost {self.cost:.6f}  lower bound {self.lower_bound:.6f}  '
                f'gap {100.0 * self.gap:.3f} %  ({self.iterations} iterations, '
                f'{self.intervals} intervals, resolution {self.resolution}, '
                f'{self.elapsed:.3f} s, stopped on {self.stop_reason})')


@nb.njit(cache=True, nogil=True, error_model='numpy')
def _block_offsets(rows, closed):
    """
    Return where each edge's block starts in a flat array (the last entry: the size).

    Edge e (location e to the next) holds a rows[e] x rows[e + 1] block, row-major:
    entry (a, b) is at ``offsets[e] + a * rows[e + 1] + b``.  Sizing blocks by each
    location's own rows keeps memory at the sum of the neighbours' products, not
    n times the largest square.
    """
    n = rows.shape[0]
    n_edges = n if closed else n - 1
    offsets = np.zeros(max(n_edges, 1) + 1, dtype=np.int64)
    for e in range(n_edges):
        offsets[e + 1] = offsets[e] + rows[e] * rows[(e + 1) % n]
    return offsets


@nb.njit(cache=True, nogil=True, error_model='numpy')
def _relayout(old, old_offsets, old_rows, new_offsets, new_rows, counts, closed):
    """Copy the valid entries (a < counts) of every block into a layout with more rows."""
    n = counts.shape[0]
    new = np.zeros(new_offsets[-1])
    for e in range(n if closed else n - 1):
        k = (e + 1) % n
        for a in range(counts[e]):
            for b in range(counts[k]):
                new[new_offsets[e] + a * new_rows[k] + b] = \
                    old[old_offsets[e] + a * old_rows[k] + b]
    return new


@nb.njit(cache=True, nogil=True, error_model='numpy')
def clamp_heading(h, low, width):
    """Return ``h`` if it lies in the interval (``low``, ``width``), else its nearer bound."""
    if width >= TWO_PI:
        return h
    d = _mod2pi(h - low)
    if d <= width:
        return h
    return low + width if d - width < TWO_PI - d else low


@nb.njit(cache=True, nogil=True, error_model='numpy')
def clamp_headings(headings, bounds):
    """Return ``headings`` moved into their intervals ``bounds`` (n, 2), in [0, 2 pi)."""
    out = np.empty(headings.shape[0])
    for i in range(headings.shape[0]):
        out[i] = _mod2pi(clamp_heading(headings[i], bounds[i, 0], bounds[i, 1]))
    return out


@nb.njit(cache=True, nogil=True, error_model='numpy')
def free_intervals(n):
    """Return (n, 2) heading intervals (low, width) that leave every heading free."""
    bounds = np.zeros((n, 2))
    for i in range(n):
        bounds[i, 1] = TWO_PI
    return bounds


@nb.njit(cache=True, nogil=True, error_model='numpy')
def _new_state(n, closed, bounds):
    """
    Return IRIS's first state (starts, widths, dirty, counts, rows, offsets, edges, choice).

    Every location holds one interval, its allowed headings ``bounds[i]`` (low, width),
    dirty, with room for _INITIAL_ROWS.
    """
    rows = np.full(n, _INITIAL_ROWS, dtype=np.int64)
    counts = np.ones(n, dtype=np.int64)
    starts = np.zeros((n, _INITIAL_ROWS))
    widths = np.zeros((n, _INITIAL_ROWS))
    dirty = np.zeros((n, _INITIAL_ROWS), dtype=np.bool_)
    # Element by element: a slice assignment compiles numba's broadcasting (cold start).
    for i in range(n):
        starts[i, 0] = bounds[i, 0]
        widths[i, 0] = bounds[i, 1]
        dirty[i, 0] = True
    offsets = _block_offsets(rows, closed)
    return (starts, widths, dirty, counts, rows, offsets, np.zeros(offsets[-1]),
            np.zeros(n, dtype=np.int64))


@nb.njit(cache=True, nogil=True, error_model='numpy')
def _grown(starts, widths, dirty, counts, rows, offsets, edges, closed):
    """
    Return (starts, widths, dirty, rows, offsets, edges) with double room where full.

    A split adds at most one interval per location, so a location is full when its
    intervals fill its rows; the arrays are returned unchanged if none is.
    """
    n = counts.shape[0]
    new_rows = rows.copy()
    grow = False
    for i in range(n):
        if counts[i] >= rows[i]:
            new_rows[i] = 2 * rows[i]
            grow = True
    if not grow:
        return starts, widths, dirty, rows, offsets, edges
    new_offsets = _block_offsets(new_rows, closed)
    edges = _relayout(edges, offsets, rows, new_offsets, new_rows, counts, closed)
    room = starts.shape[1]
    cap = new_rows.max()
    if cap > room:
        new_starts = np.zeros((n, cap))
        new_widths = np.zeros((n, cap))
        new_dirty = np.zeros((n, cap), dtype=np.bool_)
        for i in range(n):
            for j in range(room):
                new_starts[i, j] = starts[i, j]
                new_widths[i, j] = widths[i, j]
                new_dirty[i, j] = dirty[i, j]
        starts, widths, dirty = new_starts, new_widths, new_dirty
    return starts, widths, dirty, new_rows, new_offsets, edges


@nb.njit(cache=True, nogil=True, error_model='numpy')
def _update_edges(edges, offsets, rows, points, starts, widths, counts, dirty, closed):
    """Recompute the DIP of every edge entry that touches a dirty interval."""
    n = points.shape[0]
    n_edges = n if closed else n - 1
    for e in range(n_edges):
        i = e
        k = (e + 1) % n
        for a in range(counts[i]):
            for b in range(counts[k]):
                if dirty[i, a] or dirty[k, b]:
                    edges[offsets[e] + a * rows[k] + b] = dip_kernel(
                        points[i, 0], points[i, 1], starts[i, a], widths[i, a],
                        points[k, 0], points[k, 1], starts[k, b], widths[k, b])[0]
    for i in range(n):
        for a in range(counts[i]):
            dirty[i, a] = False


@nb.njit(cache=True, nogil=True, error_model='numpy')
def _dirty_pairs(counts, dirty, closed):
    """Count the edge entries the next _update_edges recomputes."""
    n = counts.shape[0]
    total = 0
    for e in range(n if closed else n - 1):
        k = (e + 1) % n
        dirty_i = 0
        for a in range(counts[e]):
            dirty_i += dirty[e, a]
        dirty_k = 0
        for b in range(counts[k]):
            dirty_k += dirty[k, b]
        # Pairs with a dirty end: all minus the clean-clean ones.
        total += counts[e] * counts[k] - (counts[e] - dirty_i) * (counts[k] - dirty_k)
    return total


@nb.njit(cache=True, nogil=True, error_model='numpy')
def _shortest_walk(weights, offsets, rows, counts, closed, choice):
    """
    Shortest walk that picks one state per location, with edge weights ``weights``.

    ``weights[offsets[e] + a * rows[e + 1] + b]`` (see :func:`_block_offsets`) is the
    cost from state a at location e to state b at the next location.  Closed walks
    return to the starting state: one DP pass per state of the location with the
    fewest states, O(min k * sum k_i k_(i+1)) (its last step only into the start).
    Writes the chosen state per location into ``choice`` and returns the walk's cost.
    """
    n = counts.shape[0]
    cap = counts.max()
    n_edges = n if closed else n - 1
    first = 0
    if closed:
        for i in range(n):
            if counts[i] < counts[first]:
                first = i
    f = np.empty(cap)
    g = np.empty(cap)
    back = np.zeros((n, cap), dtype=np.int64)
    best = np.inf
    best_start = 0
    n_starts = counts[first] if closed else 1
    for rep in range(2):
        # Pass 0 finds the best start state; pass 1 repeats it with back-pointers.
        for s in range(n_starts if rep == 0 else 1):
            start = s if rep == 0 else best_start
            i = first
            if closed:
                for a in range(counts[i]):
                    f[a] = np.inf
                f[start] = 0.0
            else:
                for a in range(counts[i]):
                    f[a] = 0.0
            for step in range(n - 1):
                e = (first + step) % n
                k = (e + 1) % n
                for b in range(counts[k]):
                    g[b] = np.inf
                stride = rows[k]
                for a in range(counts[i]):
                    fa = f[a]
                    if fa == np.inf:
                        continue
                    row = offsets[e] + a * stride
                    for b in range(counts[k]):
                        v = fa + weights[row + b]
                        if v < g[b]:
                            g[b] = v
                            if rep == 1:
                                back[k, b] = a
                for b in range(counts[k]):
                    f[b] = g[b]
                i = k
            if closed:
                # The step that closes the walk: only into the start state (O(k) a
                # start, not O(k k_first); for two locations a whole order of k less).
                row = offsets[i] + start
                total = np.inf
                for a in range(counts[i]):
                    v = f[a] + weights[row + a * rows[first]]
                    if v < total:
                        total = v
                        if rep == 1:
                            back[first, start] = a
                i = first
                end = start
            else:
                end = 0
                for b in range(counts[i]):
                    if f[b] < f[end]:
                        end = b
                total = f[end]
            if rep == 0 and total < best:
                best = total
                best_start = start
            if rep == 1:
                # Walk the back-pointers from the last location to the first.
                choice[i] = end
                for _ in range(n_edges - (1 if closed else 0)):
                    k = i
                    i = (k - 1) % n
                    choice[i] = back[k, choice[k]]
                if closed:
                    choice[first] = start
                best = total
    return best


@nb.njit(cache=True, nogil=True, error_model='numpy')
def _split_selected(starts, widths, counts, dirty, choice, min_width, closed):
    """Halve every selected interval wider than ``min_width``; return how many were split."""
    n = counts.shape[0]
    n_split = 0
    for i in range(n):
        if not closed and (i == 0 or i == n - 1):
            # An open end keeps its one interval: it has one edge, whose DIP is already
            # exact over the end's headings, so splitting it cannot tighten the bound.
            continue
        a = choice[i]
        if widths[i, a] > min_width * _WIDTH_SLACK:
            half = 0.5 * widths[i, a]
            widths[i, a] = half
            b = counts[i]
            starts[i, b] = starts[i, a] + half
            widths[i, b] = half
            dirty[i, a] = True
            dirty[i, b] = True
            counts[i] = b + 1
            n_split += 1
    return n_split


@nb.njit(cache=True, nogil=True, error_model='numpy')
def _dubins_matrix(points, candidates, n_candidates, closed, weights, offsets):
    """Fill the edge blocks of ``weights`` with unit-radius Dubins lengths (candidates)."""
    n = points.shape[0]
    n_edges = n if closed else n - 1
    # Rows of the word formulas' arguments (dubins.batch_lengths, vectorised): each
    # candidate's sine and cosine relative to an edge's chord are computed once per edge.
    args = np.empty((6, candidates.shape[1]))
    for e in range(n_edges):
        k = (e + 1) % n
        ux, uy, d = chord_frame(points[k, 0] - points[e, 0], points[k, 1] - points[e, 1])
        stride = n_candidates[k]
        heads = candidates[k]
        for b in range(stride):
            args[2, b], args[3, b] = relative_sincos(heads[b], ux, uy)
            args[5, b] = d
        for a in range(n_candidates[e]):
            sa, ca = relative_sincos(candidates[e, a], ux, uy)
            for b in range(stride):
                args[0, b] = sa
                args[1, b] = ca
                args[4, b] = _mod2pi(heads[b] - candidates[e, a])
            row = offsets[e] + a * stride
            batch_lengths(args[0, :stride], args[1, :stride], args[2, :stride],
                          args[3, :stride], args[4, :stride], args[5, :stride],
                          weights[row:row + stride])


@nb.njit(cache=True, nogil=True, error_model='numpy')
def leg_headings(points, closed, out):
    """
    Fill ``out`` (n, 3) with each location's incoming and outgoing leg direction (rad).

    The third column is their bisector (the smaller turn); an end of an open sequence
    takes its one leg's direction in all three.  With legs far below the turning radius
    a heading must match these to a fraction of the leg, finer than any interval
    resolution, so the upper bound offers them as candidates.
    """
    n = points.shape[0]
    for i in range(n):
        has_prev = closed or i > 0
        has_next = closed or i < n - 1
        p = (i - 1) % n
        k = (i + 1) % n
        incoming = 0.0
        outgoing = 0.0
        if has_prev:
            incoming = _atan2(points[i, 1] - points[p, 1], points[i, 0] - points[p, 0])
        if has_next:
            outgoing = _atan2(points[k, 1] - points[i, 1], points[k, 0] - points[i, 0])
        if not has_prev:
            incoming = outgoing
        if not has_next:
            outgoing = incoming
        out[i, 0] = incoming
        out[i, 1] = outgoing
        out[i, 2] = incoming + 0.5 * _wrap_pi(outgoing - incoming)


@nb.njit(cache=True, nogil=True, error_model='numpy')
def leg_heading_tour(points, closed, out):
    """
    Length (unit radius) of the shortest tour of ``points`` on :func:`leg_headings`.

    A feasible tour, so an upper bound on the DTP's optimum; near-straight runs of
    close locations get their straight path.  The walk is IRIS's own, over three
    candidate headings per location; ``out`` (n,) receives its headings.
    """
    n = points.shape[0]
    candidates = np.empty((n, 3))
    leg_headings(points, closed, candidates)
    counts = np.full(n, 3, dtype=np.int64)
    offsets = _block_offsets(counts, closed)
    weights = np.empty(offsets[-1])
    _dubins_matrix(points, candidates, counts, closed, weights, offsets)
    choice = np.zeros(n, np.int64)
    cost = _shortest_walk(weights, offsets, counts, counts, closed, choice)
    for i in range(n):
        out[i] = _mod2pi(candidates[i, choice[i]])
    return cost


@nb.njit(cache=True, nogil=True, error_model='numpy')
def leg_heading_cost(points, closed):
    """Length (unit radius) of :func:`leg_heading_tour`."""
    return leg_heading_tour(points, closed, np.empty(points.shape[0]))


@nb.njit(cache=True, nogil=True, error_model='numpy')
def _leg(points, i, k, hi, hk):
    return dubins_length_kernel(points[i, 0], points[i, 1], hi, points[k, 0], points[k, 1], hk,
                                1.0)


@nb.njit(cache=True, nogil=True, error_model='numpy')
def _tour_length(points, headings, closed):
    n = points.shape[0]
    total = 0.0
    for i in range(n if closed else n - 1):
        k = (i + 1) % n
        total += _leg(points, i, k, headings[i], headings[k])
    return total


@nb.njit(cache=True, nogil=True, error_model='numpy')
def _polish(points, headings, closed, step, bounds):
    """
    Hill-climb each heading against its two legs with a shrinking step (LIO idea).

    Headings stay in their intervals ``bounds`` (low, width); fixed ones do not move.
    """
    n = points.shape[0]
    # Per leg i (i to i + 1) its chord frame and length, kept current as headings move;
    # per heading its sine and cosine.
    frames = np.zeros((n, 3))
    legs = np.zeros(n)
    sines = np.empty(n)
    cosines = np.empty(n)
    for i in range(n):
        sines[i], cosines[i] = _sincos(headings[i])
    for i in range(n if closed else n - 1):
        k = (i + 1) % n
        ux, uy, d = chord_frame(points[k, 0] - points[i, 0], points[k, 1] - points[i, 1])
        frames[i, 0], frames[i, 1], frames[i, 2] = ux, uy, d
        legs[i] = chord_length(ux, uy, d, sines[i], cosines[i], headings[i], sines[k],
                               cosines[k], headings[k])
    while step >= _POLISH_MIN_STEP:
        # Coordinate descent zigzags on smooth valleys: a few sweeps per step suffice.
        improved = True
        sweeps = 0
        while improved and sweeps < _POLISH_SWEEPS:
            improved = False
            sweeps += 1
            for i in range(n):
                if bounds[i, 1] <= 0.0:
                    continue
                p = (i - 1) % n
                k = (i + 1) % n
                has_prev = closed or i > 0
                has_next = closed or i < n - 1
                current = (legs[p] if has_prev else 0.0) + (legs[i] if has_next else 0.0)
                for direction in (1.0, -1.0):
                    trial = clamp_heading(headings[i] + direction * step, bounds[i, 0],
                                          bounds[i, 1])
                    s, c = _sincos(trial)
                    before = chord_length(frames[p, 0], frames[p, 1], frames[p, 2], sines[p],
                                          cosines[p], headings[p], s, c, trial) \
                        if has_prev else 0.0
                    after = chord_length(frames[i, 0], frames[i, 1], frames[i, 2], s, c,
                                         trial, sines[k], cosines[k], headings[k]) \
                        if has_next else 0.0
                    if before + after < current - 1e-12:
                        headings[i] = _mod2pi(trial)
                        sines[i], cosines[i] = s, c
                        if has_prev:
                            legs[p] = before
                        if has_next:
                            legs[i] = after
                        improved = True
                        break
        step *= 0.5
    return _tour_length(points, headings, closed)


@nb.njit(cache=True, nogil=True, error_model='numpy')
def _lower_bound_headings(points, starts, widths, choice, closed, out_heads):
    """DIP headings of the lower-bound tour: out_heads[i] = (arrival, departure) at i."""
    n = points.shape[0]
    for i in range(n):
        out_heads[i, 0] = starts[i, choice[i]]
        out_heads[i, 1] = starts[i, choice[i]]
    for e in range(n if closed else n - 1):
        k = (e + 1) % n
        a = choice[e]
        b = choice[k]
        _, h1, h2 = dip_kernel(points[e, 0], points[e, 1], starts[e, a], widths[e, a],
                               points[k, 0], points[k, 1], starts[k, b], widths[k, b])
        out_heads[e, 1] = h1
        out_heads[k, 0] = h2


@nb.njit(cache=True, nogil=True, error_model='numpy')
def _upper_bound_candidates(points, starts, widths, counts, choice, closed, incumbent,
                            bounds, candidates):
    """
    Fill ``candidates`` (n, m) with each location's upper-bound headings; return counts.

    Per location: its interval bounds and midpoints, the lower bound's arrival and
    departure headings, the three leg headings and, if ``incumbent`` has a row per
    location, the incumbent's heading (leg and incumbent headings moved into the
    location's interval ``bounds[i]``).  An end of an open sequence has one leg
    heading, and the lower bound's heading on its missing side is an interval bound:
    the repeats are left out (a repeat comes after its first, so the walk picks the
    same headings).
    """
    n = points.shape[0]
    lb_heads = np.empty((n, 2))
    _lower_bound_headings(points, starts, widths, choice, closed, lb_heads)
    legs = np.empty((n, 3))
    leg_headings(points, closed, legs)
    has_incumbent = incumbent.shape[0] == n
    n_candidates = np.empty(n, dtype=np.int64)
    for i in range(n):
        k = counts[i]
        for a in range(k):
            candidates[i, a] = starts[i, a]
            candidates[i, k + a] = starts[i, a] + 0.5 * widths[i, a]
        first = not closed and i == 0
        last = not closed and i == n - 1
        c = 2 * k
        if not first:
            candidates[i, c] = lb_heads[i, 0]
            c += 1
        if not last:
            candidates[i, c] = lb_heads[i, 1]
            c += 1
        for j in range(1 if first or last else 3):
            candidates[i, c] = clamp_heading(legs[i, j], bounds[i, 0], bounds[i, 1])
            c += 1
        if has_incumbent:
            candidates[i, c] = clamp_heading(incumbent[i], bounds[i, 0], bounds[i, 1])
            c += 1
        n_candidates[i] = c
    return n_candidates


@nb.njit(cache=True, nogil=True, error_model='numpy')
def _picked_headings(candidates, choice):
    """Return each location's chosen candidate heading, in [0, 2*pi)."""
    out = np.empty(choice.shape[0])
    for i in range(choice.shape[0]):
        out[i] = _mod2pi(candidates[i, choice[i]])
    return out


@nb.njit(cache=True, nogil=True, error_model='numpy')
def _upper_bound(points, starts, widths, counts, choice, closed, incumbent, bounds):
    """
    Return (cost, headings) of the best tour over the upper-bound candidates, polished.

    The candidates are those of :func:`_upper_bound_candidates` (``incumbent``: headings
    of a known tour, or an empty array); the dynamic program picks the shortest walk
    over them and the polish refines it.
    """
    n = points.shape[0]
    has_incumbent = incumbent.shape[0] == n
    candidates = np.zeros((n, 2 * counts.max() + _FIXED_CANDIDATES + has_incumbent))
    n_candidates = _upper_bound_candidates(points, starts, widths, counts, choice, closed,
                                           incumbent, bounds, candidates)
    offsets = _block_offsets(n_candidates, closed)
    weights = np.empty(offsets[-1])
    _dubins_matrix(points, candidates, n_candidates, closed, weights, offsets)
    pick = np.zeros(n, dtype=np.int64)
    _shortest_walk(weights, offsets, n_candidates, n_candidates, closed, pick)
    headings = _picked_headings(candidates, pick)
    cost = _polish(points, headings, closed, TWO_PI / max(counts.max(), 4), bounds)
    return cost, headings


@dataclass(frozen=True)
class IrisParameters:
    """When IRIS stops refining: the finest resolution and the gap that is good enough."""

    k_max: int = option(1024, 'Finest heading resolution of IRIS (intervals per circle)',
                        Interval(int, 1, 1 << 20))
    gap_tolerance: float = option(
        1e-3, 'IRIS stops once (cost - lower bound) / cost is at most this; 0 refines to '
        'k_max', Interval(float, 0.0, 1.0))

    def __post_init__(self):
        check_options(self)


# A time limit of solve_dtp: seconds, or None for none.
_TIME_LIMIT = Interval(float, 0.0, open_low=True, optional=True)


def _validate(points, sequence, turning_radius, k_max, gap_tolerance, time_limit,
              heading_intervals):
    pts = check_points(points)
    seq = check_sequence(sequence, pts.shape[0])
    r = check_turning_radius(turning_radius)
    parameters = IrisParameters(k_max=k_max, gap_tolerance=gap_tolerance)
    _TIME_LIMIT.check(time_limit, 'time_limit')
    bounds = free_intervals(len(seq)) if heading_intervals is None else \
        np.ascontiguousarray(check_heading_intervals(heading_intervals, pts.shape[0])[seq])
    return pts, seq, r, parameters, bounds


class _IrisState:
    """
    Interval lists and DIP edge blocks of one IRIS run (unit turning radius).

    Each location has room for ``rows[i]`` intervals (doubled when full); edge blocks
    are sized by their two locations' rooms, so memory follows the intervals where
    they are, not n times the busiest location's square.
    """

    def __init__(self, points, closed, bounds):
        self.points = points
        self.closed = closed
        self.bounds = bounds
        (self.starts, self.widths, self.dirty, self.counts, self.rows, self.offsets,
         self.edges, self.choice) = _new_state(points.shape[0], closed, bounds)

    def _grow(self):
        """Double the room of every full location (and the interval arrays if needed)."""
        (self.starts, self.widths, self.dirty, self.rows, self.offsets,
         self.edges) = _grown(self.starts, self.widths, self.dirty, self.counts, self.rows,
                              self.offsets, self.edges, self.closed)

    def lower_bound_work(self):
        """Return the next lower bound's work: DIPs to recompute and the walk's steps."""
        counts = self.counts
        # Slices, not np.roll: this runs every iteration, also on 4-target windows.
        walk = int(counts[:-1] @ counts[1:])
        if self.closed:
            walk += int(counts[-1] * counts[0])
        starts = int(counts.min()) if self.closed else 1
        return _DIP_UNITS * int(_dirty_pairs(counts, self.dirty, self.closed)) + starts * walk

    def lower_bound(self):
        _update_edges(self.edges, self.offsets, self.rows, self.points, self.starts,
                      self.widths, self.counts, self.dirty, self.closed)
        return _shortest_walk(self.edges, self.offsets, self.rows, self.counts, self.closed,
                              self.choice)

    def split(self, resolution):
        # A split adds at most one interval per location.
        self._grow()
        return _split_selected(self.starts, self.widths, self.counts, self.dirty, self.choice,
                               TWO_PI / resolution, self.closed)

    def upper_bound_work(self):
        """Return the next upper bound's work: candidate pairs, and the polish per target."""
        m = 2 * self.counts + _FIXED_CANDIDATES + 1
        return int(m[:-1] @ m[1:] + m[-1] * m[0]) + _POLISH_UNITS_PER_TARGET * len(m)

    def upper_bound(self, incumbent):
        """Best feasible headings over interval bounds and midpoints and lower-bound headings."""
        # _upper_bound's steps, called one by one: as one kernel, the upper bound's call
        # tree is compiled a second time for the timed path (a timed solve_dtp's cold
        # compile 14.8 -> 17.3 s).
        n = self.points.shape[0]
        incumbent = _NO_HEADINGS if incumbent is None else incumbent
        candidates = np.zeros((n, 2 * int(self.counts.max()) + _FIXED_CANDIDATES
                               + (incumbent.shape[0] == n)))
        n_candidates = _upper_bound_candidates(self.points, self.starts, self.widths,
                                               self.counts, self.choice, self.closed,
                                               incumbent, self.bounds, candidates)
        offsets = _block_offsets(n_candidates, self.closed)
        weights = np.empty(offsets[-1])
        _dubins_matrix(self.points, candidates, n_candidates, self.closed, weights, offsets)
        pick = np.zeros(n, dtype=np.int64)
        _shortest_walk(weights, offsets, n_candidates, n_candidates, self.closed, pick)
        headings = _picked_headings(candidates, pick)
        cost = _polish(self.points, headings, self.closed,
                       TWO_PI / max(int(self.counts.max()), 4), self.bounds)
        return cost, headings


@nb.njit(cache=True, nogil=True, error_model='numpy')
def relative_gap(cost: float, lower: float) -> float:
    """Return (cost - lower) / cost, at least 0 (0 for a zero-length tour)."""
    if cost <= 0.0:
        return 0.0
    gap = (cost - lower) / cost
    return gap if gap > 0.0 else 0.0


# time.perf_counter() inside a kernel.  Where it is clock_gettime(CLOCK_MONOTONIC) with a
# 64-bit timespec (Linux), the kernel calls that itself: compiled code that numba caches,
# without the GIL, 40 ns a call.  Elsewhere an object-mode block calls perf_counter (with the
# GIL; numba compiles such a block at its first run in each process and caches none of it).
CLOCK_IN_KERNEL = (sys.platform.startswith('linux') and ctypes.sizeof(ctypes.c_long) == 8 and
                   time.get_clock_info('perf_counter').implementation ==
                   'clock_gettime(CLOCK_MONOTONIC)')


@intrinsic
def _monotonic_seconds(typingctx):
    def codegen(context, builder, signature, arguments):
        long = ir.IntType(64)
        timespec = ir.LiteralStructType([long, long])  # tv_sec, tv_nsec
        function = cgutils.get_or_insert_function(
            builder.module, ir.FunctionType(ir.IntType(32), [ir.IntType(32),
                                                             timespec.as_pointer()]),
            'clock_gettime')
        now = cgutils.alloca_once(builder, timespec)
        builder.call(function, [ir.Constant(ir.IntType(32), time.CLOCK_MONOTONIC), now])
        double = ir.DoubleType()
        seconds = builder.sitofp(builder.load(cgutils.gep_inbounds(builder, now, 0, 0)), double)
        nanoseconds = builder.sitofp(builder.load(cgutils.gep_inbounds(builder, now, 0, 1)),
                                     double)
        return builder.fadd(seconds, builder.fmul(nanoseconds, ir.Constant(double, 1e-9)))

    return nb.types.float64(), codegen


if CLOCK_IN_KERNEL:
    @nb.njit(cache=True, nogil=True, error_model='numpy')
    def _clock():
        return _monotonic_seconds()
else:
    @nb.njit(cache=True, error_model='numpy')
    def _clock():
        with nb.objmode(now='float64'):
            now = time.perf_counter()
        return now


@nb.njit(cache=True, nogil=True, error_model='numpy')
def iris_levels(points, closed, k_max, gap_tolerance, bounds, cutoff, deadline, levels,
                starts, widths, dirty, counts, rows, offsets, edges, choice, best, best_cost,
                lower, resolution, iterations):
    """
    Refine with IRIS for up to ``levels`` resolutions (-1: no limit) from a kept state.

    The state is :func:`_new_state`'s arrays, the best headings so far and their cost,
    the lower bound, the resolution and the iterations, all as :func:`iris_kernel`
    keeps them (unit radius); ``cutoff`` and ``deadline`` as there.  At each resolution
    the lower bound is refined until no selected interval is wider, then an upper bound
    taken.  Returns the state (the arrays that may have grown, then best, best_cost,
    lower, resolution, iterations), whether it stopped on the gap, on the deadline, and
    whether it is done (the cutoff, the gap, ``k_max`` or the deadline reached).
    """
    n = points.shape[0]
    on_gap = False
    late = False
    done = True
    while True:
        while True:
            _update_edges(edges, offsets, rows, points, starts, widths, counts, dirty, closed)
            lower = max(lower, _shortest_walk(edges, offsets, rows, counts, closed, choice))
            iterations += 1
            if lower >= cutoff:
                break
            if deadline < np.inf and _clock() >= deadline:
                late = True
                break
            starts, widths, dirty, rows, offsets, edges = _grown(
                starts, widths, dirty, counts, rows, offsets, edges, closed)
            if _split_selected(starts, widths, counts, dirty, choice, TWO_PI / resolution,
                               closed) == 0:
                break
        if lower >= cutoff or late and best.shape[0] == n:
            break
        cost, headings = _upper_bound(points, starts, widths, counts, choice, closed, best,
                                      bounds)
        if cost < best_cost:
            best_cost = cost
            best = headings
        if relative_gap(best_cost, lower) <= gap_tolerance:
            on_gap = True
            break
        if resolution >= k_max or late:
            break
        resolution = min(2 * resolution, k_max)
        levels -= 1
        if levels == 0:
            done = False
            break
    return (starts, widths, dirty, rows, offsets, edges, best, best_cost, lower, resolution,
            iterations, on_gap, late, done)


@nb.njit(cache=True, nogil=True, error_model='numpy')
def iris_kernel(points, closed, k_max, gap_tolerance, incumbent, bounds, cutoff, deadline):
    """
    IRIS in one kernel (unit radius): refine until the gap or ``k_max``, all in numba.

    The loop of :func:`solve_dtp` without its predictions, on the same kernels;
    ``incumbent`` holds the headings of a known tour (inside ``bounds``) or is empty;
    ``bounds`` (n, 2) the allowed headings (low, width) of each location; once the lower
    bound reaches ``cutoff`` (inf: never) it stops: the sequence cannot beat a tour that
    long.  It also stops after the first lower bound past ``deadline`` (a
    ``time.perf_counter()`` time; inf: none).  Returns (cost, lower bound, headings,
    intervals, max intervals, resolution, iterations, whether it stopped on the gap,
    whether on the deadline).
    """
    n = points.shape[0]
    starts, widths, dirty, counts, rows, offsets, edges, choice = _new_state(n, closed, bounds)
    best = incumbent.copy()
    best_cost = _tour_length(points, best, closed) if best.shape[0] == n else np.inf
    (_, _, _, _, _, _, best, best_cost, lower, resolution, iterations, on_gap, late,
     _) = iris_levels(points, closed, k_max, gap_tolerance, bounds, cutoff, deadline,
                      int(-1), starts, widths, dirty, counts, rows, offsets, edges, choice,
                      best, best_cost, 0.0, min(4, k_max), int(0))
    return (best_cost, lower, best, counts.sum(), counts.max(), resolution, iterations,
            on_gap, late)


class IrisRefinement:
    """
    IRIS on one sequence (unit radius), refined a few resolutions at a time.

    For a search that moves between sequences (:mod:`~wism_planner.exact`): the state of
    :func:`iris_levels` kept between calls; ``headings``, ``cost``, ``lower``,
    ``resolution`` and ``done`` as it returns them.
    """

    def __init__(self, points, closed: bool, k_max: int, gap_tolerance: float, bounds):
        self.points = points
        self.closed = bool(closed)
        self.k_max = int(k_max)
        self.gap_tolerance = float(gap_tolerance)
        self.bounds = bounds
        (self._starts, self._widths, self._dirty, self._counts, self._rows, self._offsets,
         self._edges, self._choice) = _new_state(points.shape[0], self.closed, bounds)
        self.headings = _NO_HEADINGS
        self.cost = np.inf
        self.lower = 0.0
        self.resolution = min(4, self.k_max)
        self._iterations = 0
        self.done = False

    def refine(self, cutoff: float, deadline: float, levels: int = 1) -> bool:
        """Refine ``levels`` more resolutions (see :func:`iris_levels`); True if late."""
        (self._starts, self._widths, self._dirty, self._rows, self._offsets, self._edges,
         self.headings, self.cost, self.lower, self.resolution, self._iterations, _, late,
         self.done) = iris_levels(
            self.points, self.closed, self.k_max, self.gap_tolerance, self.bounds,
            float(cutoff), float(deadline), int(levels), self._starts, self._widths,
            self._dirty, self._counts, self._rows, self._offsets, self._edges, self._choice,
            self.headings, float(self.cost), float(self.lower), self.resolution,
            self._iterations)
        return late


def solve_dtp(points, sequence, *, turning_radius: float = 1.0, closed: bool = True,
              k_max: int = IrisParameters.k_max,
              gap_tolerance: float = IrisParameters.gap_tolerance,
              time_limit: float | None = None, should_stop=None,
              initial_headings=None, heading_intervals=None) -> DTPSolution:
    """
    Find headings for visiting ``points`` in the order ``sequence`` (IRIS).

    :param points: (n, 2) array-like of target positions in metres.
    :param sequence: a permutation of range(n): the visiting order.
    :param turning_radius: minimum turning radius in metres.
    :param closed: True for a closed tour; False for the open DTP with free end headings.
    :param k_max: the finest interval resolution (intervals per full circle).
    :param gap_tolerance: stop once (cost - lower_bound) / cost is at most this;
        0.0 refines until ``k_max``.
    :param time_limit: wall-clock budget in seconds, or None.
    :param should_stop: polled after every lower-bound iteration; True stops as on
        the time limit.  Without it and without ``time_limit`` the run is one numba
        call (:func:`iris_kernel`), with the same result.
    :param initial_headings: headings (rad, sequence order) of a known tour: the
        result is never longer than it (headings outside their intervals are moved to
        the nearer bound first).
    :param heading_intervals: (n, 2) allowed headings per point (``points`` order, not
        sequence order) as (low, width) radians counter-clockwise from low: width 0
        fixes the heading, 2 pi or more leaves it free; None: all free.  The result's
        headings lie in their intervals and the lower bound holds for them.
    :return: the best feasible headings found, with a lower bound.
    :raises ValueError: on non-finite points, a sequence that is not a permutation of
        range(n) or an invalid parameter.
    """
    t0 = time.perf_counter()
    pts, seq, r, parameters, bounds = _validate(points, sequence, turning_radius, k_max,
                                                gap_tolerance, time_limit, heading_intervals)
    k_max, gap_tolerance = parameters.k_max, parameters.gap_tolerance
    deadline = None if time_limit is None else t0 + float(time_limit)
    n = pts.shape[0]
    closed = bool(closed)
    if n == 1:
        return _solution(seq, bounds[:, 0] % TWO_PI, 0.0, 0.0, closed, r, 1, 1, 1, 0, t0,
                         StopReason.EXACT)
    unit = np.ascontiguousarray(pts[seq] / r)
    best_headings = None
    if initial_headings is not None:
        best_headings = np.mod(np.asarray(initial_headings, dtype=np.float64), TWO_PI)
        if best_headings.shape != (n,) or not np.all(np.isfinite(best_headings)):
            raise ValueError(f'initial_headings must hold {n} finite headings; got shape '
                             f'{best_headings.shape}')
        best_headings = clamp_headings(best_headings, bounds)
    if time_limit is None and should_stop is None:
        incumbent = _NO_HEADINGS if best_headings is None else best_headings
        cost, lower, headings, intervals, max_intervals, resolution, iterations, on_gap, _ = \
            iris_kernel(unit, closed, int(k_max), float(gap_tolerance), incumbent, bounds,
                        np.inf, np.inf)
        return _solution(seq, headings, cost * r, min(lower, cost) * r, closed, r, intervals,
                         max_intervals, resolution, iterations, t0,
                         StopReason.GAP if on_gap else StopReason.K_MAX)
    lower = 0.0
    best_cost = np.inf if best_headings is None else _tour_length(unit, best_headings, closed)
    state = _IrisState(unit, closed, bounds)
    iterations = 0
    seconds_per_unit = _UPPER_BOUND_SECONDS_PER_UNIT
    # The rate grows with the intervals (cache misses): the last growth is assumed again.
    growth = _UPPER_BOUND_SAFETY
    upper_bounds = 0
    seconds_per_step = _LOWER_BOUND_SECONDS_PER_UNIT
    resolution = min(4, int(k_max))
    stop_reason = StopReason.K_MAX
    while True:
        out_of_time = False
        while True:
            steps = state.lower_bound_work()
            started = time.perf_counter()
            if iterations and best_headings is not None and deadline is not None and \
                    started + _PREDICTION_SAFETY * seconds_per_step * steps >= deadline:
                # The bound so far stands: a tour exists, and this iteration would
                # end after the deadline.
                out_of_time = True
                cancelled = False
                break
            lower = max(lower, state.lower_bound())
            iterations += 1
            if steps:
                seconds_per_step = (time.perf_counter() - started) / steps
            cancelled = should_stop is not None and bool(should_stop())
            if cancelled or (deadline is not None and time.perf_counter() >= deadline):
                out_of_time = True
                break
            if state.split(resolution) == 0:
                break
        work = state.upper_bound_work()
        if best_headings is not None and (out_of_time or (
                deadline is not None and
                time.perf_counter() + growth * seconds_per_unit * work >= deadline)):
            # A feasible tour exists: another upper bound (a dynamic program over every
            # interval and a polish, ~0.6 s at n = 5000) would overrun the budget.
            stop_reason = StopReason.CANCELLED if cancelled else StopReason.TIME_LIMIT
            break
        started = time.perf_counter()
        cost, headings = state.upper_bound(best_headings)
        measured = (time.perf_counter() - started) / work
        if upper_bounds and seconds_per_unit > 0.0:
            growth = max(_UPPER_BOUND_SAFETY, measured / seconds_per_unit)
        upper_bounds += 1
        seconds_per_unit = measured
        if cost < best_cost:
            best_cost, best_headings = cost, headings
        gap = relative_gap(best_cost, lower)
        if out_of_time:
            stop_reason = StopReason.CANCELLED if cancelled else StopReason.TIME_LIMIT
            break
        if gap <= gap_tolerance:
            stop_reason = StopReason.GAP
            break
        if resolution >= k_max:
            stop_reason = StopReason.K_MAX
            break
        resolution = min(2 * resolution, int(k_max))
    return _solution(seq, best_headings, best_cost * r, min(lower, best_cost) * r, closed, r,
                     int(state.counts.sum()), int(state.counts.max()), resolution, iterations,
                     t0, stop_reason)


def _solution(seq, headings, cost, lower, closed, r, intervals, max_intervals, resolution,
              iterations, t0, stop_reason):
    seq = np.array(seq, dtype=np.int64)
    headings = np.array(headings, dtype=np.float64)
    seq.flags.writeable = False
    headings.flags.writeable = False
    return DTPSolution(sequence=seq, headings=headings, cost=float(cost),
                       lower_bound=float(lower), gap=relative_gap(cost, lower),
                       closed=closed, turning_radius=r, intervals=intervals,
                       max_intervals=max_intervals, resolution=resolution,
                       iterations=iterations,
                       elapsed=time.perf_counter() - t0, stop_reason=stop_reason)


def tour_poses(points, sequence, headings, turning_radius: float, step: float,
               closed: bool = True, altitudes=None) -> np.ndarray:
    """
    Poses (x, y, heading) every ``step`` metres along the tour, through every target.

    With ``altitudes`` (one z per point, metres) a fourth column holds z, linear in arc
    length along each leg from one location's z to the next's.
    """
    order = np.asarray(sequence)
    ordered = np.asarray(points, dtype=np.float64)[order]
    heights = None if altitudes is None else np.asarray(altitudes, dtype=np.float64)[order]
    n = len(ordered)
    if n == 1:
        first = [*ordered[0], headings[0]]
        return np.array([first if heights is None else first + [heights[0]]])
    states = np.column_stack([ordered, np.asarray(headings, dtype=np.float64)])
    legs = n if closed else n - 1
    following = (np.arange(legs) + 1) % n
    poses, leg, along, lengths = sample_legs(states[:legs], states[following], turning_radius,
                                             step)
    if heights is None:
        return poses
    # Row j of a leg lies j * step along it, its last row at its end.
    share = np.divide(along, lengths[leg], out=np.zeros(len(poses)), where=lengths[leg] > 0.0)
    return np.column_stack([poses, heights[leg] + (heights[following[leg]] - heights[leg]) *
                            share])
