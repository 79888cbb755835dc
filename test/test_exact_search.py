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


"""The local search on true Dubins lengths."""

import math
import time

import numpy as np
import pytest
from support import leg_lengths

from wism_planner.budget import Deadline
from wism_planner.dtp import solve_dtp
from wism_planner.dubins import dubins_length
from wism_planner.etsp import etsp_sequence, euclidean_tour
from wism_planner.exact_search import (_tour_leg, BackgroundSearch, candidate_lists, improve_tour,
                                       search_round)
from wism_planner.instances import random_instance


@pytest.fixture(scope='module', autouse=True)
def kernels():
    """Compile (or load) the kernels first: deadlines below would count their compile."""
    points = random_instance(12, 1.0, seed=0)
    improve_tour(points, np.arange(12), np.zeros(12), deadline=Deadline(60.0), max_kicks=1)
    search_round(points, np.arange(12), np.zeros(12), 1.0, Deadline(60.0), timed=False)


def test_a_reversed_leg_with_turned_headings_has_the_same_length():
    """The theorem the 2-opt move rests on: a path driven backwards, headings turned by pi."""
    rng = np.random.default_rng(0)
    for _ in range(200):
        (x1, y1, x2, y2), (h1, h2) = rng.uniform(-3, 3, 4), rng.uniform(0, 2 * math.pi, 2)
        forward = dubins_length((x1, y1, h1), (x2, y2, h2), 1.5)
        backward = dubins_length((x2, y2, h2 + math.pi), (x1, y1, h1 + math.pi), 1.5)
        assert backward == pytest.approx(forward, rel=1e-9, abs=1e-12)


def test_the_tour_leg_memo_never_returns_a_stale_length():
    """Lookups that repeat, or change one end or one heading: each is the leg's own length."""
    rng = np.random.default_rng(3)
    points = rng.uniform(-2.0, 2.0, (4, 2))
    headings = rng.uniform(0.0, 2.0 * math.pi, 3)
    memo = np.full((4, 4), -1.0)
    hits = 0
    for _ in range(400):
        a, b = rng.choice(4, 2, replace=False)
        ha, hb = rng.choice(headings, 2)
        fresh = memo[a, 0] == b and memo[a, 1] == ha and memo[a, 2] == hb
        hits += fresh
        expected = dubins_length((*points[a], ha), (*points[b], hb))
        assert _tour_leg(points, a, ha, b, hb, memo) == pytest.approx(expected, rel=1e-12)
    assert 0 < hits < 400


def start(points, radius=1.0):
    sequence = etsp_sequence(points) if len(points) > 3 else np.arange(len(points))
    solution = solve_dtp(points, sequence, turning_radius=radius, k_max=16,
                         gap_tolerance=0.02)
    return sequence, solution.headings


@pytest.mark.parametrize('n, density, radius', [(40, 1.0, 1.0), (60, 10.0, 2.0),
                                                (30, 0.1, 0.5)])
def test_the_result_is_a_tour_never_longer_than_the_start(n, density, radius):
    """Permutation from 0; its reported length is the scalar legs' sum; no longer."""
    points = random_instance(n, density, seed=n) * radius
    sequence, headings = start(points, radius)
    before = sum(leg_lengths(points, sequence, headings, radius))
    result = improve_tour(points, sequence, headings, radius, deadline=Deadline(0.3), seed=1)
    assert result.sequence[0] == 0 and sorted(result.sequence) == list(range(n))
    after = sum(leg_lengths(points, result.sequence, result.headings, radius))
    assert result.cost == pytest.approx(after, rel=1e-9)
    assert after <= before * (1 + 1e-12)
    # The Euclidean tour's quick headings leave percents on the table everywhere.
    assert after < 0.99 * before


def test_hard_instances(hard_instance):
    sequence, headings = start(hard_instance)
    before = sum(leg_lengths(hard_instance, sequence, headings))
    result = improve_tour(hard_instance, sequence, headings, deadline=Deadline(0.2), seed=2)
    assert sorted(result.sequence) == list(range(len(hard_instance)))
    after = sum(leg_lengths(hard_instance, result.sequence, result.headings))
    assert result.cost == pytest.approx(after, rel=1e-9, abs=1e-12)
    assert after <= before * (1 + 1e-12) + 1e-12


def best_two_opt_gain(points, sequence, headings):
    """Largest gain of one 2-opt move (stretch reversed, its headings turned): brute force."""
    n = len(sequence)
    total = sum(leg_lengths(points, sequence, headings))
    best = 0.0
    for i in range(n):
        for j in range(i + 2, n if i > 0 else n - 1):
            order = np.concatenate([sequence[:i + 1], sequence[i + 1:j + 1][::-1],
                                    sequence[j + 1:]])
            turned = np.concatenate([headings[:i + 1], headings[i + 1:j + 1][::-1] + math.pi,
                                     headings[j + 1:]])
            best = max(best, total - sum(leg_lengths(points, order, turned)))
    return best


@pytest.mark.parametrize('seed', range(3))
def test_the_descent_ends_at_a_two_opt_optimum(seed):
    """With 11 targets every target is a candidate of every other: no 2-opt move is left."""
    points = random_instance(11, 1.0, seed=seed)
    sequence, headings = start(points)
    result = improve_tour(points, sequence, headings, iterate=False)
    assert result.local_optimum
    assert best_two_opt_gain(points, result.sequence, result.headings) <= 1e-7 * result.cost


def test_a_later_descent_deadline_finishes_the_descent_and_nothing_else():
    """Past its deadline the search stops at once; the descent's own one lets it finish."""
    points = random_instance(11, 1.0, seed=3)
    sequence, headings = start(points)
    cut = improve_tour(points, sequence, headings, deadline=Deadline(0.0), seed=0)
    assert not cut.local_optimum
    # As a search round runs it (the polish would need time of the deadline's).
    result = improve_tour(points, sequence, headings, deadline=Deadline(0.0), seed=0,
                          polish=False, descent_deadline=Deadline(30.0))
    assert result.local_optimum and result.kicks == 0
    assert best_two_opt_gain(points, result.sequence, result.headings) <= 1e-7 * result.cost
    assert result.cost < sum(leg_lengths(points, sequence, headings))


def best_stretch_move_gain(points, sequence, headings, longest):
    """
    Largest gain of moving a stretch of 2 to ``longest`` targets, by brute force.

    The stretch goes between c and its successor, either way round (turned headings
    when reversed), for c a candidate of one of its ends; headings stay.
    """
    n = len(sequence)
    candidates = candidate_lists(points)
    conf = [(*points[t], h) for t, h in zip(sequence, headings)]
    turned = [(x, y, h + math.pi) for x, y, h in conf]
    # Legs between tour positions: forward, into a turned end, out of a turned start.
    leg = np.array([[dubins_length(a, b) for b in conf] for a in conf])
    into_turned = np.array([[dubins_length(a, b) for b in turned] for a in conf])
    out_of_turned = np.array([[dubins_length(a, b) for b in conf] for a in turned])
    best = 0.0
    for first in range(n):
        for length in range(2, min(longest, n - 3) + 1):
            last, p, q = (first + length - 1) % n, (first - 1) % n, (first + length) % n
            removal = leg[p, first] + leg[last, q] - leg[p, q]
            for k in range(length, n - 1):
                c, cn = (first + k) % n, (first + k + 1) % n
                if sequence[c] not in candidates[sequence[first]] and \
                        sequence[c] not in candidates[sequence[last]]:
                    continue
                keep = leg[c, first] + leg[last, cn]
                turn = into_turned[c, last] + out_of_turned[first, cn]
                best = max(best, removal - (min(keep, turn) - leg[c, cn]))
    return best


def test_the_descent_ends_at_an_optimum_of_long_stretch_moves():
    """A dense set, where moving whole passes merges loops: no move of <= 30 targets is left."""
    points = random_instance(100, 10.0, seed=0)
    sequence, headings = start(points)
    result = improve_tour(points, sequence, headings, iterate=False, polish=False)
    assert best_stretch_move_gain(points, result.sequence, result.headings, 30) <= \
        1e-9 * result.cost


def assert_headings_locally_optimal(points, result):
    """Assert that turning any one heading a little either way lengthens the tour."""
    total = sum(leg_lengths(points, result.sequence, result.headings))
    for i in range(len(points)):
        for delta in (1e-3, -1e-3):
            turned = result.headings.copy()
            turned[i] += delta
            assert sum(leg_lengths(points, result.sequence, turned)) >= total - 1e-9


def test_each_heading_is_locally_optimal_against_its_legs():
    points = random_instance(30, 1.0, seed=4)
    sequence, headings = start(points)
    assert_headings_locally_optimal(points, improve_tour(points, sequence, headings,
                                                         iterate=False))


def test_after_kicks_the_final_descent_refines_the_headings():
    """The kicks refine headings coarsely; a final descent polishes the best tour."""
    points = random_instance(30, 1.0, seed=4)
    sequence, headings = start(points)
    result = improve_tour(points, sequence, headings, max_kicks=200, seed=1)
    assert result.kicks == 200 and result.local_optimum
    assert_headings_locally_optimal(points, result)


def test_kicks_only_ever_keep_shorter_tours():
    """The iterated search starts at the descent's optimum and never ends above it."""
    points = random_instance(80, 1.0, seed=5)
    sequence, headings = start(points)
    descent = improve_tour(points, sequence, headings, iterate=False)
    iterated = improve_tour(points, sequence, headings, deadline=Deadline(0.5), seed=0)
    assert iterated.kicks > 0
    assert iterated.cost <= descent.cost * (1 + 1e-12)
    assert iterated.cost == pytest.approx(sum(leg_lengths(points, iterated.sequence,
                                                          iterated.headings)), rel=1e-9)


def test_the_deadline_and_cancel_end_it():
    points = random_instance(2000, 1.0, seed=6)
    # Our own Euclidean tour: LKH without a deadline takes 45 s at this size.
    sequence, headings = euclidean_tour(points), np.zeros(2000)
    improve_tour(points[:20], np.arange(20), np.zeros(20), deadline=Deadline(0.05))
    for deadline in (Deadline(0.2), Deadline(None, lambda: True)):
        t0 = time.perf_counter()
        result = improve_tour(points, sequence, headings, deadline=deadline)
        assert time.perf_counter() - t0 < 0.2 + 1.0
        assert sorted(result.sequence) == list(range(2000))
    # Cancelled before the first move: no local optimum is claimed.
    assert not result.local_optimum


def test_a_search_round_reheads_then_searches():
    """The bound holds for the start's sequence; the search ends no longer than IRIS."""
    points = random_instance(40, 1.0, seed=7)
    sequence, headings = start(points)
    solution, result = search_round(points, sequence, headings, 1.0, Deadline(0.5), seed=0)
    assert solution.lower_bound <= sum(leg_lengths(points, sequence, solution.headings))
    assert result.cost <= solution.cost * (1 + 1e-12)
    assert result.cost == pytest.approx(sum(leg_lengths(points, result.sequence,
                                                        result.headings)), rel=1e-9)


def test_an_untimed_round_is_reproducible():
    points = random_instance(40, 1.0, seed=8)
    sequence, headings = start(points)
    first, second = (search_round(points, sequence, headings, 1.0, Deadline(60.0), seed=s,
                                  timed=False)[1] for s in (0, 1))
    np.testing.assert_array_equal(first.sequence, second.sequence)
    np.testing.assert_array_equal(first.headings, second.headings)


def test_the_background_search_improves_a_posted_tour_and_stops():
    points = random_instance(60, 1.0, seed=9)
    sequence, headings = start(points)
    cost = sum(leg_lengths(points, sequence, headings))
    search = BackgroundSearch(points, 1.0, sequence, headings, cost,
                              time.perf_counter() + 0.6, seed=0)
    time.sleep(0.8)
    t0 = time.perf_counter()
    search.close()
    assert time.perf_counter() - t0 < 0.5
    better_sequence, better_headings = search.take()
    assert sorted(better_sequence) == list(range(60))
    assert sum(leg_lengths(points, better_sequence, better_headings)) < cost
    assert search.take() is None


def test_close_stops_the_background_search_early_and_reraises_its_error():
    points = random_instance(300, 1.0, seed=10)
    sequence, headings = etsp_sequence(points), np.zeros(300)
    search = BackgroundSearch(points, 1.0, sequence, headings, math.inf,
                              time.perf_counter() + 30.0)
    time.sleep(0.2)
    t0 = time.perf_counter()
    search.close()
    assert time.perf_counter() - t0 < 0.5
    broken = BackgroundSearch(points, 1.0, sequence[:10], headings, 1.0,
                              time.perf_counter() + 30.0)
    with pytest.raises(ValueError, match='sequence'):
        broken.close()


@pytest.mark.parametrize('n', [2, 11, 60, 400])
def test_candidates_are_the_nearest_and_more_where_targets_are_dense(n):
    base = np.random.default_rng(n).uniform(-1.0, 1.0, (n, 2))
    counts = []
    for scale in (100.0, 10.0, 3.0, 1.0, 0.1):
        pts = np.ascontiguousarray(base * scale)
        lists = candidate_lists(pts)
        k = lists.shape[1]
        counts.append(k)
        assert min(10, n - 1) <= k <= 24
        # Brute force: every row holds k nearest others (ties aside), nearest first.
        distances = np.hypot(*(pts[:, None, :] - pts[None, :, :]).transpose(2, 0, 1))
        np.fill_diagonal(distances, np.inf)
        kth = np.sort(distances, axis=1)[:, k - 1]
        rows = np.arange(n)[:, None]
        assert np.all(lists != rows)
        assert np.all(distances[rows, lists] <= kth[:, None] + 1e-12)
        assert np.all(np.diff(distances[rows, lists], axis=1) >= -1e-12)
    # The same set ever denser (in turning radii) never gets fewer candidates.
    assert counts == sorted(counts)
    if n >= 60:
        assert counts[0] == 10 and counts[-1] == 24
