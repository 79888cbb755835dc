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


import numpy as np
import pytest

from support import dense_optimum
from wism_planner.dtp import solve_dtp
from wism_planner.dubins import dubins_length
from wism_planner.instances import random_instance
from wism_planner.windows import canonical_key, canonical_window, WindowedIris, windows


def windowed_leg_sum(points, sequence, headings, turning_radius=1.0, window_size=3):
    """
    Return (1/w) x the leg lengths inside every window, for fixed headings (eq:exact).

    Each leg lies in w windows, so this is the closed tour's length when windows() is
    right.
    """
    heading_of = dict(zip(np.asarray(sequence).tolist(), np.asarray(headings).tolist()))
    total = 0.0
    for window in windows(sequence, window_size):
        for a, b in zip(window[:-1], window[1:]):
            total += dubins_length((*points[a], heading_of[a]), (*points[b], heading_of[b]),
                                   turning_radius)
    return total / window_size


def test_windows_are_cyclic():
    """Row i holds w + 1 consecutive entries starting at position i, wrapping around."""
    rows = windows([4, 2, 0, 1, 3], 3)
    np.testing.assert_array_equal(rows, [[4, 2, 0, 1], [2, 0, 1, 3], [0, 1, 3, 4],
                                         [1, 3, 4, 2], [3, 4, 2, 0]])
    with pytest.raises(ValueError):
        windows([0, 1], 0)
    with pytest.raises(ValueError):
        windows([0], 3)


@pytest.mark.parametrize('n', [2, 3])
def test_fewer_targets_than_a_window_wrap_and_still_give_the_tour(n):
    """Fewer than w + 1 targets: windows wrap around; each leg still counts w times."""
    points = random_instance(n, 1.0, seed=n)
    sequence = np.arange(n)[::-1]
    rows = windows(sequence, 3)
    assert rows.shape == (n, 4)
    for i, row in enumerate(rows):
        np.testing.assert_array_equal(row, [sequence[(i + k) % n] for k in range(4)])
    headings = np.random.default_rng(n).uniform(0, 2 * np.pi, n)
    closed = sum(dubins_length((*points[sequence[i]], headings[i]),
                               (*points[sequence[(i + 1) % n]], headings[(i + 1) % n]))
                 for i in range(n))
    total = windowed_leg_sum(points, sequence, headings, 1.0, 3)
    assert total == pytest.approx(closed, rel=1e-9)


def test_window_key_is_reversal_symmetric():
    """A window and its reverse share a key; other windows do not."""
    def key(window):
        return canonical_key(np.array(window, dtype=np.int64), 5)

    assert key((3, 1, 4, 2)) == key((2, 4, 1, 3))
    assert key((3, 1, 4, 2)) != key((3, 4, 1, 2))


@pytest.mark.parametrize('window_size', [2, 3, 5])
def test_window_sums_with_fixed_headings_give_the_tour(window_size):
    """eq:exact: (1/w) x the window leg sums equals the closed tour length for given headings."""
    points = random_instance(12, 1.0, seed=2)
    sequence = np.random.default_rng(2).permutation(12)
    solution = solve_dtp(points, sequence, k_max=64)
    total = windowed_leg_sum(points, sequence, solution.headings, 1.0, window_size)
    assert total == pytest.approx(solution.cost, rel=1e-9)


@pytest.mark.parametrize('density, seed', [(0.5, 1), (1.0, 2), (4.0, 3)])
def test_windowed_lower_bounds_are_below_the_closed_tour(density, seed):
    """
    The windowed bound (eq. 10) is below the closed optimum, so below any closed tour.

    Each leg lies in w windows and a window's open optimum is at most its legs' cost
    under the closed tour's headings: (1/w) sum of window optima <= the closed optimum.
    """
    points = random_instance(8, density, seed)
    sequence = np.random.default_rng(seed).permutation(8)
    closed = solve_dtp(points, sequence, k_max=1024, gap_tolerance=0.0)
    wiris = WindowedIris(points, k_max=64)
    bound = wiris.tour_lower_bound(sequence)
    assert bound <= closed.cost + 1e-9
    assert bound <= dense_optimum(points, sequence, 1.0, 180) + 1e-9
    assert bound <= wiris.tour_estimate(sequence)


def test_cache_is_shared_by_reversed_windows():
    """Evaluating a sequence and its reverse solves each window once, with equal results."""
    points = random_instance(9, 1.0, seed=4)
    sequence = np.random.default_rng(4).permutation(9)
    wiris = WindowedIris(points, k_max=16)
    forward = wiris.tour_estimate(sequence)
    solved = wiris.cached_windows
    assert solved == 9
    assert wiris.tour_estimate(sequence[::-1]) == pytest.approx(forward, rel=1e-12)
    assert wiris.cached_windows == solved
    fresh = WindowedIris(points, k_max=16)
    assert fresh.tour_estimate(sequence[::-1]) == pytest.approx(forward, rel=1e-9)


def test_reversed_window_has_the_same_open_cost():
    """The open DTP of a window and of its reverse have the same cost."""
    points = random_instance(4, 1.0, seed=7)
    a = solve_dtp(points, [0, 1, 2, 3], closed=False, k_max=1024, gap_tolerance=0.0)
    b = solve_dtp(points, [3, 2, 1, 0], closed=False, k_max=1024, gap_tolerance=0.0)
    assert a.cost == pytest.approx(b.cost, rel=2e-3)
    assert max(a.lower_bound, b.lower_bound) <= min(a.cost, b.cost) + 1e-9


def test_bad_sequences_raise():
    """A sequence that is not a permutation of the targets raises ValueError."""
    wiris = WindowedIris(random_instance(5, 1.0, seed=1))
    with pytest.raises(ValueError, match='permutation'):
        wiris.tour_estimate([0, 1, 2, 3, 3])
    with pytest.raises(ValueError):
        WindowedIris([[0.0, 0.0], [np.nan, 1.0]])


def test_wiris_cache_is_bounded():
    """
    The table holds max_cached slots rounded up to a power of two; estimates do not change.

    Twelve targets have 36 windows in three tours, far more than the 8 slots of
    max_cached = 5, so entries are evicted and solved again.
    """
    points = random_instance(12, 1.0, seed=3)
    small = WindowedIris(points, k_max=8, max_cached=5)
    full = WindowedIris(points, k_max=8)
    rng = np.random.default_rng(4)
    for _ in range(3):
        seq = rng.permutation(12)
        assert small.tour_estimate(seq) == full.tour_estimate(seq)
        assert small.cached_windows <= 8
    with pytest.raises(ValueError):
        WindowedIris(points, max_cached=0)


@pytest.mark.parametrize('n, window_size, density', [(2, 3, 1.0), (9, 3, 0.3), (12, 4, 5.0)])
def test_numba_window_costs_are_open_iris_of_each_window(n, window_size, density):
    """
    Each window's cost and bound are the timed open IRIS of it; the tour's are their sums / w.

    The window is solved in its canonical orientation (shared with its reverse); eq. 9
    and eq. 10 at a turning radius other than 1.
    """
    radius = 2.5
    points = random_instance(n, density, seed=n) * radius
    sequence = np.random.default_rng(n).permutation(n)
    wiris = WindowedIris(points, turning_radius=radius, window_size=window_size, k_max=16)
    costs, bounds = [], []
    for window in windows(sequence, window_size):
        canonical = window.copy()
        canonical_window(canonical)
        reference = solve_dtp(points[canonical], np.arange(window_size + 1),
                              turning_radius=radius, closed=False, k_max=16,
                              gap_tolerance=0.0, time_limit=1e6)
        cost, bound = wiris.window_cost(window)
        assert cost == pytest.approx(reference.cost, rel=1e-12)
        assert bound == pytest.approx(reference.lower_bound, rel=1e-12)
        costs.append(cost)
        bounds.append(bound)
    assert wiris.tour_estimate(sequence) == pytest.approx(sum(costs) / window_size, rel=1e-12)
    assert wiris.tour_lower_bound(sequence) == pytest.approx(sum(bounds) / window_size,
                                                             rel=1e-12)
    with pytest.raises(ValueError, match='window must hold'):
        wiris.window_cost([0] * window_size)
    with pytest.raises(ValueError, match='window must hold'):
        wiris.window_cost([n] * (window_size + 1))


@pytest.mark.parametrize('threads, max_cached', [(1, 1 << 20), (2, 1 << 20), (2, 4)])
def test_batch_estimates_are_the_windows_timed_iris(threads, max_cached):
    """
    tour_estimates gives each row (1/w) Σ of its windows' timed open IRIS (eq. 9).

    The batch repeats rows, holds a row and its reverse (shared windows) and rows that
    share windows with the cache from an earlier batch; 4 slots evict within a batch.
    """
    n, radius = 10, 1.5
    points = random_instance(n, 1.0, seed=2) * radius
    rng = np.random.default_rng(2)
    first = np.stack([rng.permutation(n) for _ in range(3)])
    second = np.concatenate([first[:1], first[:1], first[1:2, ::-1],
                             np.stack([rng.permutation(n) for _ in range(3)])])
    reference = {}

    def window_cost(window):
        canonical = window.copy()
        canonical_window(canonical)
        key = tuple(canonical)
        if key not in reference:
            reference[key] = solve_dtp(points[canonical], np.arange(4), turning_radius=radius,
                                       closed=False, k_max=16, gap_tolerance=0.0,
                                       time_limit=1e6).cost
        return reference[key]

    with WindowedIris(points, turning_radius=radius, k_max=16, max_cached=max_cached,
                      threads=threads) as wiris:
        for batch in (first, second):
            estimates = wiris.tour_estimates(batch)
            expected = [sum(window_cost(w) for w in windows(row, 3)) / 3 for row in batch]
            np.testing.assert_allclose(estimates, expected, rtol=1e-12)
        assert wiris.tour_estimates(np.zeros((0, n), dtype=np.int64)).shape == (0,)
        with pytest.raises(ValueError, match='permutation'):
            wiris.tour_estimates(np.zeros((1, n), dtype=np.int64))
        with pytest.raises(ValueError, match='sequences must be'):
            wiris.tour_estimates(first[:, :-1])
    with pytest.raises(ValueError, match='threads'):
        WindowedIris(points, threads=0)
