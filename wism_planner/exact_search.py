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
Local search on true Dubins lengths: the memetic step after the surrogate EA.

The state is a closed tour with a heading at every target; a move's gain is measured
by the Dubins lengths of the legs it changes.  Driven backwards, a Dubins path is a
forward path between the same points with both headings turned by pi, so
``L((a, ha), (b, hb)) = L((b, hb + pi), (a, ha + pi))``: reversing a stretch of the
tour and turning its headings by pi changes only the two legs at its ends (2-opt).
Or-opt moves a stretch of up to 30 targets that starts or ends at a target to beside
one of its candidates, either way round (a single target gets its best sampled heading
for the new place); chords, and the shortest paths to a point, bound a move's legs
before they are computed.  A heading move
re-optimises one heading against its two legs.  The first descent moves stretches of
up to 3 targets only, then it goes on with the long ones.  Don't-look bits restart only the
targets around an accepted move.  Iterated local search kicks the local optimum by a
double bridge inside a small window and keeps the result only if it is shorter.
Every accepted move shortens the tour, so the result is never longer than the input.
"""

import math
import threading
import time
from typing import NamedTuple

import numba as nb
import numpy as np

from .budget import Deadline
from .dtp import DTPSolution, solve_dtp
from .dubins import _mod2pi, _sincos, chord_frame, chord_length, dubins_length_kernel
from .etsp import (_dist, _move_segment, neighbour_lists, next_active, reverse_stretch,
                   start_at_zero)
from .intervals import reach_length

# Nearest neighbours per target tried as new adjacencies: about as many as lie within
# _NEIGHBOUR_RADIUS turning radii, between the two bounds.  Where targets are dense the
# tour's next target is seldom among the nearest (it must lie ahead of the turn): n = 100,
# 1 s, 6 instances x 5 seeds, mean C_r d = 1 / 10: 0.492 / 0.367 with 10 neighbours,
# 0.488 / 0.358 with 16, 0.488 / 0.351 with 24, 0.490 / 0.355 with 32; d = 10 at 10 s
# (3 x 5): 0.349 with 10, 0.338 with 24.
_MIN_NEIGHBOURS = 10
_MAX_NEIGHBOURS = 24
_NEIGHBOUR_RADIUS = 2.0
# Headings sampled per circle for a relocated target, and for a heading move before its
# step-halving refinement, which stops at _SEARCH_STEP rad while the search runs and at
# _FINE_STEP in the final descent.  Most heading moves of the search are undone by the
# next kick: n = 100, 2 s of kicks (benchmarks/exact_search.py, 16 instances), C_r
# d = 1 / 10: 0.499 / 0.403 at 1e-5 rad (736 / 514 kicks/s), 0.498 / 0.392 at 1e-4,
# 0.501 / 0.385 at 1e-3, 0.486 / 0.377 at 1e-2 (2,377 / 2,040), 0.490 / 0.372 at 3e-2,
# 0.496 / 0.377 at 0.1.
_SAMPLES = 8
_SEARCH_STEP = 1e-2
_FINE_STEP = 1e-5
_FINE_RESERVE = 2.0
# Smallest gain accepted (unit radius), and the smallest gain of a heading move that
# makes its neighbours active again (smaller ones are kept without: they would ripple
# along the tour for a few nanometres).
_EPS = 1e-9
_HEADING_GAIN = 1e-6
# Targets spanned by a kick's double bridge, at most; once the search is stale (see
# _STALE_KICKS_PER_TARGET), the wider window.
_KICK_WINDOW = 12
_STALE_KICK_WINDOW = 30
# Targets examined per kernel call of the first descent, and kicks per call of the
# iterated search, before the deadline is checked again (a few milliseconds).
_CHUNK_STEPS = 100
_CHUNK_KICKS = 4
# After this many kicks per target without a new best, a kicked tour up to this fraction
# longer than the current one is accepted too (the best is kept aside): n = 100, 10 s,
# d = 1 / 10: C_r 0.477 / 0.353 -> 0.471 / 0.351; accepting from the first kick gave
# 0.471 / 0.349 but 0.492 / 0.379 at 1 s (0.487 / 0.374 without; stale-gated 0.486 / 0.378).
_STALE_KICKS_PER_TARGET = 2
_ACCEPT_LONGER = 1e-3
# A round of search_round: IRIS to this resolution and gap, in at most this share of
# the round, re-heads the tour; the local search goes on from its headings.
_ROUND_K_MAX = 256
_ROUND_GAP = 2e-3
_ROUND_IRIS_SHARE = 0.2
_ROUND_IRIS_SECONDS_PER_TARGET = 2e-4
# Or-opt's longest stretch: in dense sets the tour is a few loops, and whole passes must
# move to merge them; a candidate costs 3 legs whatever the length.  n = 100, 1 s, 20
# instances x 5 seeds, mean C_r d = 1 / 10: 0.496 / 0.353 with 3 targets, 0.497 / 0.349
# with 30; d = 10 at 10 s (3 x 5): 0.340 -> 0.332.  A sweep gets slower (n = 5000,
# d = 10, from our Euclidean tour: 3.1 s to 5363 m with 3; then 30: 7.7 s to 4639 m,
# 16: 7.8 s to 4832 m, 10: 5.7 s to 5130 m), so the first descent takes the short
# stretches only.
_SHORT_SEGMENT = 3
_MAX_SEGMENT = 30
PI = math.pi

# The small helpers that take the tour's arrays (here and etsp._dist) are inlined: a call
# passes each array with an atomic reference-count increment and decrement, 14 % of the
# iterated search's time at n = 100, d = 10 (perf).  Inlined, the same kicks and moves
# run faster (benchmarks/exact_search.py, side by side, n = 100 / 500, d = 1 and 10:
# kicks per second +11 to +26 %, descents 12-16 % shorter); the compile takes as long.
# Inlining the moves themselves into _descend gained nothing more.


@nb.njit(cache=True, nogil=True, error_model='numpy', inline='always')
def _leg(pts, a, ha, b, hb):
    return dubins_length_kernel(pts[a, 0], pts[a, 1], ha, pts[b, 0], pts[b, 1], hb, 1.0)


@nb.njit(cache=True, nogil=True, error_model='numpy', inline='always')
def _tour_leg(pts, a, ha, b, hb, memo):
    """
    Return the leg a -> b of the tour: from ``memo`` if a's row holds these ends.

    A row per target a: (b, ha, hb, length) of the last leg out of a computed here.
    Exact keys: a hit returns what :func:`_leg` would, so the search is the same.  Most
    legs that Or-opt computed per kick were the tour's own, unchanged since the last
    look (n = 100 from LKH's tour: 2,600 of 3,600 at d = 1, 2,600 of 6,400 at d = 10).
    """
    if memo[a, 0] == b and memo[a, 1] == ha and memo[a, 2] == hb:
        return memo[a, 3]
    length = _leg(pts, a, ha, b, hb)
    memo[a, 0] = b
    memo[a, 1] = ha
    memo[a, 2] = hb
    memo[a, 3] = length
    return length


@nb.njit(cache=True, nogil=True, error_model='numpy', inline='always')
def _direction(pts, a, b):
    return math.atan2(pts[b, 1] - pts[a, 1], pts[b, 0] - pts[a, 0])


@nb.njit(cache=True, nogil=True, error_model='numpy', inline='always')
def _via(pts, x, hx, t, y, hy):
    """
    Return the legs x -> t -> y with x's and y's headings fixed, for :func:`_via_cost`.

    Each leg's chord frame and the fixed headings' sines and cosines: a heading of t
    then costs one sine and cosine for both legs, and no square root.
    """
    ux1, uy1, d1 = chord_frame(pts[t, 0] - pts[x, 0], pts[t, 1] - pts[x, 1])
    ux2, uy2, d2 = chord_frame(pts[y, 0] - pts[t, 0], pts[y, 1] - pts[t, 1])
    sx, cx = _sincos(hx)
    sy, cy = _sincos(hy)
    return (ux1, uy1, d1, sx, cx, hx, ux2, uy2, d2, sy, cy, hy)


@nb.njit(cache=True, nogil=True, error_model='numpy')
def _via_cost(via, h):
    """Return the length of the legs of :func:`_via` with t's heading ``h``."""
    ux1, uy1, d1, sx, cx, hx, ux2, uy2, d2, sy, cy, hy = via
    s, c = _sincos(h)
    return chord_length(ux1, uy1, d1, sx, cx, hx, s, c, h) + \
        chord_length(ux2, uy2, d2, s, c, h, sy, cy, hy)


@nb.njit(cache=True, nogil=True, error_model='numpy', inline='always')
def _place(pts, via, x, t, y, current, best):
    """
    Return (cost, heading) of the best sampled heading of t between x and y.

    The candidates: the chord directions around t and _SAMPLES headings around the
    circle from ``current``, whose cost (``best``) the caller knows; the legs
    x -> t -> y of ``via``.
    """
    best_h = current
    for k in range(_SAMPLES + 2):
        if k == 0:
            h = _direction(pts, x, y)
        elif k == 1:
            h = _direction(pts, x, t)
        elif k == 2:
            h = _direction(pts, t, y)
        else:
            # current + pi among them (_SAMPLES even): the target driven the other way.
            h = current + (k - 2) * (2.0 * PI / _SAMPLES)
        cost = _via_cost(via, h)
        if cost < best:
            best = cost
            best_h = h
    return best, _mod2pi(best_h)


@nb.njit(cache=True, nogil=True, error_model='numpy')
def _refine(via, h, cost, min_step):
    """Step-halving descent of t's heading from h (cost: the legs of ``via``); (cost, h)."""
    step = PI / _SAMPLES
    while step >= min_step:
        moved = False
        for sign in (1.0, -1.0):
            trial = h + sign * step
            value = _via_cost(via, trial)
            if value < cost - 1e-13:
                cost = value
                h = trial
                moved = True
                break
        if not moved:
            step *= 0.5
    return cost, _mod2pi(h)


@nb.njit(cache=True, nogil=True, error_model='numpy')
def _reheading(pts, tour, pos, head, t, min_step, fixed):
    """
    Give t its best heading against its two legs (to ``min_step`` rad); the gain (>= 0).

    The target ``fixed`` (-1: none) keeps its heading.
    """
    if t == fixed:
        return 0.0
    n = tour.shape[0]
    i = pos[t]
    x = tour[(i - 1) % n]
    y = tour[(i + 1) % n]
    via = _via(pts, x, head[x], t, y, head[y])
    before = _via_cost(via, head[t])
    cost, h = _place(pts, via, x, t, y, head[t], before)
    cost, h = _refine(via, h, cost, min_step)
    if cost < before - _EPS:
        head[t] = h
        return before - cost
    return 0.0


@nb.njit(cache=True, nogil=True, error_model='numpy')
def _heading_move(pts, tour, pos, head, t, min_step, fixed):
    """Re-head t; True if that gained at least _HEADING_GAIN (then its legs changed)."""
    return _reheading(pts, tour, pos, head, t, min_step, fixed) >= _HEADING_GAIN


@nb.njit(cache=True, nogil=True, error_model='numpy')
def _reverse(tour, pos, head, first, last, fixed):
    """
    Reverse positions first..last (or the other side) and turn their headings by pi.

    Either side gives the same tour (driven the other way round, every leg keeps its
    length); the shorter is reversed, unless it holds the target ``fixed`` (-1: none),
    whose heading must not turn.
    """
    n = tour.shape[0]
    inner = (last - first) % n + 1
    # reverse_stretch reverses the shorter side: that side's headings turn.
    if 2 * inner > n:
        start, count = (last + 1) % n, n - inner
    else:
        start, count = first, inner
    if fixed >= 0 and (pos[fixed] - start) % n < count:
        start, count = (start + count) % n, n - count
        for k in range(count // 2):
            a = (start + k) % n
            b = (start + count - 1 - k) % n
            tour[a], tour[b] = tour[b], tour[a]
            pos[tour[a]] = a
            pos[tour[b]] = b
        for k in range(count):
            t = tour[(start + k) % n]
            head[t] = _mod2pi(head[t] + PI)
        return
    for k in range(count):
        t = tour[(start + k) % n]
        head[t] = _mod2pi(head[t] + PI)
    reverse_stretch(tour, pos, first, last)


@nb.njit(cache=True, nogil=True, error_model='numpy')
def _activate_around(tour, pos, active, t):
    n = tour.shape[0]
    i = pos[t]
    for k in (-1, 0, 1):
        active[tour[(i + k) % n]] = True


@nb.njit(cache=True, nogil=True, error_model='numpy', inline='always')
def _oriented_leg(pts, a, ha, b, hb, direction):
    """Return the leg between a and b in tour order: a -> b for ``direction`` 1, else b -> a."""
    return _leg(pts, a, ha, b, hb) if direction == 1 else _leg(pts, b, hb, a, ha)


@nb.njit(cache=True, nogil=True, error_model='numpy', inline='always')
def _oriented_tour_leg(pts, a, ha, b, hb, direction, memo):
    """Return the tour's leg between a and b, as :func:`_oriented_leg`, by :func:`_tour_leg`."""
    return _tour_leg(pts, a, ha, b, hb, memo) if direction == 1 else \
        _tour_leg(pts, b, hb, a, ha, memo)


@nb.njit(cache=True, nogil=True, error_model='numpy', inline='always')
def _set_ends(touched, ends):
    """Write a move's six ends (a tuple) to ``touched``, element by element (cold start)."""
    for k in range(6):
        touched[k] = ends[k]


@nb.njit(cache=True, nogil=True, error_model='numpy')
def _two_opt(pts, tour, pos, head, neighbours, a, touched, fixed, memo):
    """
    Apply the first improving 2-opt move that makes a neighbour adjacent to a.

    ``touched`` receives the move's four ends; ``fixed`` (-1: none) keeps its heading;
    ``memo``: the tour's legs (:func:`_tour_leg`).
    """
    n = tour.shape[0]
    i = pos[a]
    for direction in (1, -1):
        b = tour[(i + direction) % n]
        # Legs in tour order: a before b when direction is 1, after it when -1.
        old_ab = _oriented_tour_leg(pts, a, head[a], b, head[b], direction, memo)
        for m in range(neighbours.shape[1]):
            c = neighbours[a, m]
            j = pos[c]
            d = tour[(j + direction) % n]
            if c == b or d == a:
                continue
            # ... a b ... c d ...  ->  ... a c^ ... b^ d ...  (mirrored for direction -1)
            old = old_ab + _oriented_tour_leg(pts, c, head[c], d, head[d], direction, memo)
            if old - _dist(pts, a, c) - _dist(pts, b, d) <= _EPS:
                continue
            new = _oriented_leg(pts, a, head[a], c, head[c] + PI, direction) + \
                _oriented_leg(pts, b, head[b] + PI, d, head[d], direction)
            if new < old - _EPS:
                if direction == 1:
                    _reverse(tour, pos, head, (i + 1) % n, j, fixed)
                else:
                    _reverse(tour, pos, head, j, (i - 1) % n, fixed)
                _set_ends(touched, (a, b, c, d, a, c))
                return True
    return False


@nb.njit(cache=True, nogil=True, error_model='numpy')
def _or_opt(pts, tour, pos, head, neighbours, a, scratch, touched, fixed, max_segment, legs,
            memo):
    """
    Apply the first improving move of a stretch of 1 to ``max_segment`` targets at a.

    The stretch starts or ends at a and goes between a neighbour c of a and c's
    successor, either way round; a single target takes its best sampled heading there.
    ``touched`` receives the targets whose legs changed (6 of them).  A stretch that
    holds ``fixed`` (-1: none) stays where it is.  ``legs`` (a row per neighbour c, 10
    columns) keeps what every stretch shares: c's leg to its successor cn, the four legs
    between a and c or cn (once a stretch needs them), cn, the positions of c and cn
    after a's, and the distances from c and cn to a; ``memo`` the tour's legs
    (:func:`_tour_leg`).

    Each candidate is bounded before its legs are computed: legs are no shorter than
    their chords (nor, for a single target, than the shortest paths to and from its
    point); a leg that every stretch or every candidate shares is computed once.
    """
    n = tour.shape[0]
    ia = pos[a]
    ha = head[a]
    for m in range(neighbours.shape[1]):
        legs[m, 0] = -1.0
        c = neighbours[a, m]
        jc = pos[c]
        cn = tour[(jc + 1) % n]
        legs[m, 5] = cn
        legs[m, 6] = (jc - ia) % n
        legs[m, 7] = (pos[cn] - ia) % n
        legs[m, 8] = _dist(pts, c, a)
        legs[m, 9] = _dist(pts, a, cn)
    # The tour's legs into a and out of it: the removed legs at a's end of every stretch.
    into_a = _tour_leg(pts, tour[(ia - 1) % n], head[tour[(ia - 1) % n]], a, ha, memo)
    out_of_a = _tour_leg(pts, a, ha, tour[(ia + 1) % n], head[tour[(ia + 1) % n]], memo)
    for length in range(1, max_segment + 1):
        if length > n - 3:
            break
        for side in range(1 if length == 1 else 2):
            # Side 0: the stretch starts at a; side 1: it ends there.  o is its other end.
            first = ia if side == 0 else (ia - length + 1) % n
            if fixed >= 0 and (pos[fixed] - first) % n < length:
                continue
            last = (first + length - 1) % n
            p = tour[(first - 1) % n]
            q = tour[(last + 1) % n]
            s0 = tour[first]
            s1 = tour[last]
            o = s1 if side == 0 else s0
            if side == 0:
                removed = into_a + (out_of_a if length == 1 else
                                    _tour_leg(pts, s1, head[s1], q, head[q], memo))
            else:
                removed = out_of_a + _tour_leg(pts, p, head[p], s0, head[s0], memo)
            # The gain of taking the stretch out, bounded by the chord that closes the gap
            # until a candidate needs it exactly.
            removal = removed - _dist(pts, p, q)
            closed = False
            if removal <= _EPS:
                continue
            for m in range(neighbours.shape[1]):
                # No move where c or cn lies in the stretch (etsp.insertion_successor's
                # rule): by positions after a's, side 0's holds 0 to length - 1, side 1's 0
                # and n - length + 1 to n - 1.
                oc = legs[m, 6]
                ocn = legs[m, 7]
                if side == 0:
                    if oc < length or ocn < length:
                        continue
                elif oc == 0 or ocn == 0 or oc > n - length or ocn > n - length:
                    continue
                c = neighbours[a, m]
                cn = int(legs[m, 5])
                if legs[m, 0] < 0.0:
                    # c's successor is the same for every stretch it can take.
                    legs[m, 0] = _tour_leg(pts, c, head[c], cn, head[cn], memo)
                    for k in range(1, 5):
                        legs[m, k] = -1.0
                base = legs[m, 0]
                if side == 0:
                    chords = min(legs[m, 8] + _dist(pts, s1, cn),
                                 _dist(pts, c, s1) + legs[m, 9]) - base
                else:
                    chords = min(_dist(pts, c, s0) + legs[m, 9],
                                 legs[m, 8] + _dist(pts, s0, cn)) - base
                if removal - chords <= _EPS:
                    continue
                if not closed:
                    removal = removed - _leg(pts, p, head[p], q, head[q])
                    closed = True
                    if removal - chords <= _EPS:
                        continue
                if length == 1:
                    if reach_length(pts[c, 0], pts[c, 1], head[c], pts[a, 0], pts[a, 1]) + \
                            reach_length(pts[cn, 0], pts[cn, 1], head[cn] + PI, pts[a, 0],
                                         pts[a, 1]) - base >= removal:
                        continue
                    via = _via(pts, c, head[c], a, cn, head[cn])
                    cost, h = _place(pts, via, c, a, cn, ha, _via_cost(via, ha))
                    if removal - (cost - base) > _EPS:
                        # Run-time arguments: literals would compile _move_segment again.
                        _move_segment(tour, pos, first, length, c, bool(False), scratch)
                        head[a] = h
                        _set_ends(touched, (p, q, a, a, c, cn))
                        return True
                    continue
                # Kept in order (s0 after c) or turned (s1 after c).  Each way's leg at a
                # (computed once a stretch needs it: every stretch shares it) and its leg
                # at the other end are bounded by their chords before they are computed;
                # half of _EPS covers the rounding of a leg against its chord.
                if side == 0:
                    keep_column, turn_column = 1, 2
                    keep_at_a, turn_at_a = legs[m, 8], legs[m, 9]
                    keep_chord = _dist(pts, o, cn)
                    turn_chord = _dist(pts, c, o)
                else:
                    keep_column, turn_column = 3, 4
                    keep_at_a, turn_at_a = legs[m, 9], legs[m, 8]
                    keep_chord = _dist(pts, c, o)
                    turn_chord = _dist(pts, o, cn)
                keep = turn = math.inf
                if removal - (keep_at_a + keep_chord - base) > 0.5 * _EPS:
                    if legs[m, keep_column] < 0.0:
                        legs[m, keep_column] = _leg(pts, c, head[c], a, ha) if side == 0 \
                            else _leg(pts, a, ha, cn, head[cn])
                    keep = legs[m, keep_column] - base
                    if removal - (keep + keep_chord) > _EPS:
                        keep += _leg(pts, o, head[o], cn, head[cn]) if side == 0 else \
                            _leg(pts, c, head[c], o, head[o])
                    else:
                        keep = math.inf
                if removal - (turn_at_a + turn_chord - base) > 0.5 * _EPS:
                    if legs[m, turn_column] < 0.0:
                        legs[m, turn_column] = _leg(pts, a, ha + PI, cn, head[cn]) \
                            if side == 0 else _leg(pts, c, head[c], a, ha + PI)
                    turn = legs[m, turn_column] - base
                    if removal - (turn + turn_chord) > _EPS:
                        turn += _leg(pts, c, head[c], o, head[o] + PI) if side == 0 else \
                            _leg(pts, o, head[o] + PI, cn, head[cn])
                    else:
                        turn = math.inf
                if removal - min(keep, turn) > _EPS:
                    flip = turn < keep
                    if flip:
                        for k in range(length):
                            t = tour[(first + k) % n]
                            head[t] = _mod2pi(head[t] + PI)
                    _move_segment(tour, pos, first, length, c, flip, scratch)
                    _set_ends(touched, (p, q, s0, s1, c, cn))
                    return True
    return False


@nb.njit(cache=True, nogil=True, error_model='numpy')
def _descend(pts, tour, pos, head, neighbours, active, cursor, max_steps, scratch, touched,
             moves, min_step, fixed, max_segment, legs, memo):
    """
    Apply improving moves from active targets; True once none is active.

    ``moves[0]`` counts the moves made (heading moves included); ``fixed`` (-1: none)
    keeps its heading.

    For each active target: a 2-opt move, else an Or-opt move, else a better
    heading; after a move the targets around its changed legs are re-headed and
    made active.
    """
    for _ in range(max_steps):
        a = next_active(active, cursor)
        if a < 0:
            return True
        if _two_opt(pts, tour, pos, head, neighbours, a, touched, fixed, memo) or \
                _or_opt(pts, tour, pos, head, neighbours, a, scratch, touched, fixed,
                        max_segment, legs, memo):
            for t in touched:
                _reheading(pts, tour, pos, head, t, min_step, fixed)
                active[t] = True
            moves[0] += 1
            continue
        if _heading_move(pts, tour, pos, head, a, min_step, fixed):
            _activate_around(tour, pos, active, a)
            moves[0] += 1
            continue
        active[a] = False
    return False


@nb.njit(cache=True, nogil=True, error_model='numpy')
def _tour_cost(pts, tour, head, memo):
    n = tour.shape[0]
    total = 0.0
    for i in range(n):
        a = tour[i]
        b = tour[(i + 1) % n]
        total += _tour_leg(pts, a, head[a], b, head[b], memo)
    return total


@nb.njit(cache=True, nogil=True, error_model='numpy')
def _next_random(state):
    """xorshift64*: advance ``state[0]``; return a uniform integer in [0, 2^53)."""
    x = state[0]
    x ^= x >> np.uint64(12)
    x ^= x << np.uint64(25)
    x ^= x >> np.uint64(27)
    state[0] = x
    return np.int64((x * np.uint64(2685821657736338717)) >> np.uint64(11))


@nb.njit(cache=True, nogil=True, error_model='numpy')
def _double_bridge(tour, pos, state, window, scratch):
    """
    Swap two adjacent stretches inside a random window: A B C D -> A C B D.

    Returns (start, u, v): A ends at position ``start``, B held ``u`` targets and C
    ``v - u``.
    """
    n = tour.shape[0]
    start = _next_random(state) % n
    span = min(window, n - 1)
    # Cut points 0 < u < v <= span: stretch B = (start+1 .. start+u), C = (.. start+v).
    u = 1 + _next_random(state) % (span - 1)
    v = u + 1 + _next_random(state) % (span - u)
    for k in range(v - u):
        scratch[k] = tour[(start + u + 1 + k) % n]
    for k in range(u):
        scratch[v - u + k] = tour[(start + 1 + k) % n]
    for k in range(v):
        t = scratch[k]
        at = (start + 1 + k) % n
        tour[at] = t
        pos[t] = at
    return start, u, v


@nb.njit(cache=True, nogil=True, error_model='numpy')
def _iterate(pts, tour, pos, head, neighbours, active, cursor, kicks, state, best_cost,
             current, scratch, touched, saved_tour, saved_head, moves, best_tour, best_head,
             stale, fixed, legs, memo):
    """
    Kick and descend ``kicks`` times; returns (best cost, current cost, new bests).

    ``best_tour``/``best_head`` hold the best tour, of ``best_cost``; ``tour``/``head``
    the current one, a local optimum of cost ``current``.  ``stale[0]`` counts the kicks
    since the last new best: past _STALE_KICKS_PER_TARGET per target, a kick that
    lengthens the current tour by less than _ACCEPT_LONGER is kept too.
    """
    n = tour.shape[0]
    kept = 0
    for _ in range(kicks):
        stuck = stale[0] >= _STALE_KICKS_PER_TARGET * n
        window = min(_STALE_KICK_WINDOW if stuck else _KICK_WINDOW, n - 1)
        # Element by element, as below: array assignments compile numba's broadcasting and
        # its shape errors (cold start).
        for i in range(n):
            saved_tour[i] = tour[i]
            saved_head[i] = head[i]
            active[i] = False
        start, u, v = _double_bridge(tour, pos, state, window, scratch)
        # The ends of the three new legs.
        for k in (0, 1, v - u, v - u + 1, v, v + 1):
            t = tour[(start + k) % n]
            _reheading(pts, tour, pos, head, t, _SEARCH_STEP, fixed)
            active[t] = True
        # int(): the global as a literal would make numba compile _descend a second time.
        while not _descend(pts, tour, pos, head, neighbours, active, cursor, 100 * n, scratch,
                           touched, moves, _SEARCH_STEP, fixed, int(_MAX_SEGMENT), legs, memo):
            pass
        cost = _tour_cost(pts, tour, head, memo)
        stale[0] += 1
        if cost < best_cost - _EPS:
            best_cost = cost
            for i in range(n):
                best_tour[i] = tour[i]
                best_head[i] = head[i]
            kept += 1
            stale[0] = 0
        slack = _ACCEPT_LONGER if stale[0] >= _STALE_KICKS_PER_TARGET * n else 0.0
        if cost < current * (1.0 + slack) - _EPS:
            current = cost
        else:
            for i in range(n):
                tour[i] = saved_tour[i]
                head[i] = saved_head[i]
                pos[tour[i]] = i
    return best_cost, current, kept


class SearchResult(NamedTuple):
    """
    A tour improved on true lengths: sequence from 0, headings, length (m), kicks.

    ``local_optimum`` says whether the descent over short stretches finished (no 2-opt,
    heading or Or-opt move of up to 3 targets improves the tour), the final one's with
    ``polish``.
    """

    sequence: np.ndarray
    headings: np.ndarray
    cost: float
    kicks: int
    improvements: int
    local_optimum: bool


def improve_tour(points, sequence, headings, turning_radius: float = 1.0,
                 deadline: Deadline | None = None, seed=None, iterate: bool = True,
                 max_kicks: int | None = None, polish: bool = True,
                 fixed: int | None = None,
                 descent_deadline: Deadline | None = None) -> SearchResult:
    """
    Return the tour (``headings`` in sequence order) improved on true lengths.

    ``fixed``: the index of a target whose heading stays as given (a start pose).
    ``descent_deadline``: the first descent's, if not ``deadline``'s (a later one lets
    it finish; the rest starts only before ``deadline``).

    Descends to a local optimum of the 2-opt, Or-opt and heading moves (Or-opt's
    stretches up to 3 targets long, then up to 30) and then, with ``iterate``, kicks and
    descends again until ``deadline`` expires (or after ``max_kicks`` kicks); never
    longer than the input.  The search refines headings to 0.01 rad; with ``polish``, a
    final descent (stretches up to 3) takes the best tour's to 1e-5 rad (time for it is
    kept back from the long stretches and the kicks; leave it to a caller that re-heads
    the tour by IRIS next).  Sets of fewer than 5 targets are returned as they are.
    """
    r = float(turning_radius)
    pts = np.ascontiguousarray(np.asarray(points, dtype=np.float64) / r)
    tour = np.array(sequence, dtype=np.int64)
    n = len(tour)
    head = np.empty(n)
    head[tour] = np.mod(np.asarray(headings, dtype=np.float64), 2.0 * math.pi)
    deadline = deadline or Deadline()
    # The tour's legs by their ends and headings (_tour_leg); -1: none yet.
    memo = np.full((n, 4), -1.0)
    if n < 5:
        tour = start_at_zero(tour)
        return SearchResult(tour, head[tour], _tour_cost(pts, tour, head, memo) * r, 0, 0, True)
    pos = np.empty(n, dtype=np.int64)
    pos[tour] = np.arange(n)
    neighbours = candidate_lists(pts)
    active = np.ones(n, dtype=np.bool_)
    cursor = np.zeros(1, dtype=np.int64)
    scratch = np.empty(n, dtype=np.int64)
    touched = np.empty(6, dtype=np.int64)
    legs = np.empty((neighbours.shape[1], 10))
    start_cost = _tour_cost(pts, tour, head, memo)
    start_tour, start_head = tour.copy(), head.copy()
    moves = np.zeros(1, dtype=np.int64)
    fixed = -1 if fixed is None else int(fixed)
    t0 = time.perf_counter()

    def converge(min_step, until, max_segment=_SHORT_SEGMENT):
        """Descend until a whole sweep makes no move (True) or ``until`` expires."""
        swept_at = -1
        while not until.expired():
            if _descend(pts, tour, pos, head, neighbours, active, cursor, _CHUNK_STEPS,
                        scratch, touched, moves, min_step, fixed, max_segment, legs, memo):
                # A target is left inactive when only a neighbour's heading moved a
                # little: sweep all until one whole sweep makes no move.
                if moves[0] == swept_at:
                    return True
                swept_at = moves[0]
                active[:] = True
        return False

    descended = converge(_SEARCH_STEP, descent_deadline or deadline)
    # The final descent to _FINE_STEP, from a local optimum, took 1.3-1.9 times the first
    # descent's time (n = 100-2000, LKH's tour): the long stretches and the kicks leave
    # it twice that.
    reserve = _FINE_RESERVE * (time.perf_counter() - t0) if polish else 0.0
    if descended:
        active[:] = True
    converged = descended and converge(_SEARCH_STEP, deadline.until(deadline.end - reserve),
                                       _MAX_SEGMENT)
    cost = _tour_cost(pts, tour, head, memo)
    kicks = kept = 0
    # Kicks go on until the deadline: without one there is no end.
    if converged and iterate and (math.isfinite(deadline.end) or max_kicks is not None):
        # Any seed numpy takes (None, int, SeedSequence, Generator); xorshift needs one bit.
        state = np.array([np.random.default_rng(seed).integers(1, 2**63)], dtype=np.uint64)
        saved_tour = np.empty_like(tour)
        saved_head = np.empty_like(head)
        best_tour = tour.copy()
        best_head = head.copy()
        stale = np.zeros(1, dtype=np.int64)
        current = cost
        kicking = deadline.until(deadline.end - reserve)
        while not kicking.expired() and (max_kicks is None or kicks < max_kicks):
            chunk = _CHUNK_KICKS if max_kicks is None else min(_CHUNK_KICKS, max_kicks - kicks)
            cost, current, more = _iterate(pts, tour, pos, head, neighbours, active, cursor,
                                           chunk, state, cost, current, scratch, touched,
                                           saved_tour, saved_head, moves, best_tour, best_head,
                                           stale, fixed, legs, memo)
            kept += more
            kicks += chunk
        tour, head = best_tour, best_head
        pos[tour] = np.arange(n)
    if descended and polish:
        active[:] = True
        descended = converge(_FINE_STEP, deadline)
        cost = _tour_cost(pts, tour, head, memo)
    if not cost < start_cost:
        tour, head, cost = start_tour, start_head, start_cost
    tour = start_at_zero(tour)
    return SearchResult(tour, head[tour], cost * r, kicks, kept, descended)


def candidate_lists(pts) -> np.ndarray:
    """
    Return each target's nearest others (unit turning radius), as many as the density asks.

    The count estimates the targets within _NEIGHBOUR_RADIUS from the median distance
    to the _MIN_NEIGHBOURS-th nearest: k targets within a distance delta suggest
    k (radius / delta)^2 within the radius.
    """
    neighbours = neighbour_lists(pts, _MAX_NEIGHBOURS)
    if neighbours.shape[1] <= _MIN_NEIGHBOURS:
        return neighbours
    delta = float(np.median(np.hypot(*(pts[neighbours[:, _MIN_NEIGHBOURS - 1]] - pts).T)))
    wanted = _MIN_NEIGHBOURS * (_NEIGHBOUR_RADIUS / max(delta, 1e-12)) ** 2
    count = int(np.clip(round(wanted), _MIN_NEIGHBOURS, _MAX_NEIGHBOURS))
    return np.ascontiguousarray(neighbours[:, :count])


def next_round(deadline: Deadline, round_seconds: float) -> Deadline:
    """Return the next round's deadline: ``round_seconds``, or a quarter of what is left."""
    return deadline.until(time.perf_counter() + max(round_seconds, deadline.remaining() / 4))


def search_round(points, sequence, headings, turning_radius: float, deadline: Deadline,
                 seed=None, timed: bool = True, fixed: int | None = None,
                 heading_intervals=None,
                 descent_deadline: Deadline | None = None) -> tuple[DTPSolution, SearchResult]:
    """
    Return (IRIS solution, search result) of one round on the tour, within ``deadline``.

    IRIS re-heads ``sequence`` globally from ``headings`` (its bound holds for that
    sequence), then :func:`improve_tour` goes on from its headings; with
    ``descent_deadline`` IRIS and the first descent may go on until it.  Untimed
    (``timed`` False: a result that must not depend on timing), IRIS runs to its gap
    and the local search only descends.  ``heading_intervals`` (points order) bound
    IRIS's headings; the target ``fixed`` keeps its heading in the local search.
    """
    limit = _ROUND_IRIS_SHARE * deadline.remaining()
    if descent_deadline is not None:
        # A share of a short round cuts IRIS after its coarsest resolutions, whose
        # headings are far from the sequence's best (n = 1000, d = 10, a 0.28 s round:
        # 32 % longer); a descent from them re-heads, and its moves fit those headings.
        # Before the first descent IRIS gets what a resolution of 16 headings takes.
        limit = min(max(limit, _ROUND_IRIS_SECONDS_PER_TARGET * len(sequence)),
                    descent_deadline.remaining())
    limit = max(limit, 1e-4) if timed else None
    solution = solve_dtp(points, sequence, turning_radius=turning_radius, k_max=_ROUND_K_MAX,
                         gap_tolerance=_ROUND_GAP, time_limit=limit,
                         should_stop=deadline.cancelled, initial_headings=headings,
                         heading_intervals=heading_intervals)
    # Its headings are rough (_SEARCH_STEP): the next round's IRIS, or the planner's
    # final one, re-heads the tour.
    result = improve_tour(points, sequence, solution.headings, turning_radius,
                          deadline=deadline, seed=seed, iterate=timed, polish=False,
                          fixed=fixed, descent_deadline=descent_deadline)
    return solution, result


class BackgroundSearch:
    """
    Rounds of :func:`search_round` on a thread of their own, beside another search.

    The kernels release the GIL, so the thread takes a second core.  ``post`` hands
    it a shorter tour to continue from; ``take`` returns its newest improvement
    once.  It stops at ``end`` (a ``time.perf_counter()`` value) or on ``close``,
    which re-raises an error of the thread.
    """

    def __init__(self, points, turning_radius: float, sequence, headings, cost: float,
                 end: float, seed=None, round_seconds: float = 0.5, fixed: int | None = None,
                 heading_intervals=None):
        self._points = points
        self._r = turning_radius
        # search_round's: the target whose heading stays, the headings IRIS may take.
        self._constraints = {'fixed': fixed, 'heading_intervals': heading_intervals}
        self._start = (np.array(sequence), np.array(headings), float(cost))
        self._posted = None
        self._fresh = None
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._deadline = Deadline(max(end - time.perf_counter(), 0.0), self._stop.is_set)
        self._rng = np.random.default_rng(seed)
        self._round_seconds = round_seconds
        self._error = None
        self._thread = threading.Thread(target=self._run, name='wism_local_search',
                                        daemon=True)
        self._thread.start()

    def post(self, sequence, headings, cost: float) -> None:
        """Offer a tour; the next round starts from it if it is shorter than its own."""
        with self._lock:
            self._posted = (np.array(sequence), np.array(headings), float(cost))

    def take(self):
        """Return (sequence, headings) of the newest improvement not taken yet, or None."""
        with self._lock:
            fresh, self._fresh = self._fresh, None
        return fresh

    def close(self) -> None:
        """Stop the thread and wait for it (one kernel chunk); re-raise its error."""
        self._stop.set()
        self._thread.join()
        if self._error is not None:
            raise self._error

    def _run(self):
        try:
            sequence, headings, cost = self._start
            while not self._deadline.expired():
                with self._lock:
                    posted, self._posted = self._posted, None
                if posted is not None and posted[2] < cost:
                    sequence, headings, cost = posted
                _, result = search_round(self._points, sequence, headings, self._r,
                                         next_round(self._deadline, self._round_seconds),
                                         self._rng, **self._constraints)
                # Never longer than the round's IRIS tour, which is never longer than
                # the start.
                if result.cost < cost:
                    sequence, headings, cost = result.sequence, result.headings, result.cost
                    with self._lock:
                        self._fresh = (sequence, headings)
        except Exception as error:  # noqa: B902 - re-raised in the caller's thread
            self._error = error
