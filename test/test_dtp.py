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


import itertools
import math
from pathlib import Path
import threading
import time

import numpy as np
import pytest

from support import dense_optimum, leg_lengths
from wism_planner.dtp import (_block_offsets, _shortest_walk, iris_kernel, leg_heading_cost,
                              leg_heading_tour, leg_headings, solve_dtp)
from wism_planner.dubins import dubins_length
from wism_planner.instances import random_instance

GDIP_N10 = Path(__file__).resolve().parents[1] / 'test' / 'data' / 'gdip-n10.txt'


@pytest.mark.parametrize('n, seed', [(4, 0), (6, 1), (9, 2), (12, 3)])
def test_iris_brackets_dense_sampling(n, seed):
    """IRIS at k_max=1024: cost <= dense DP optimum at k=64 and lower bound <= it at k=360."""
    points = random_instance(n, seed=seed)
    sequence = np.random.default_rng(seed).permutation(n)
    solution = solve_dtp(points, sequence, k_max=1024, gap_tolerance=0.0)
    assert solution.lower_bound <= solution.cost
    assert solution.cost <= dense_optimum(points, sequence, 1.0, 64) + 1e-9
    k360 = dense_optimum(points, sequence, 1.0, 360)
    assert solution.lower_bound <= k360 + 1e-9
    assert solution.cost <= k360 * 1.002


@pytest.mark.parametrize('closed', [True, False])
@pytest.mark.parametrize('seed', range(6))
def test_the_shortest_walk_is_the_best_choice_of_states(closed, seed):
    """Brute force over every choice of one state per location; blocks wider than used."""
    rng = np.random.default_rng(seed)
    for n in range(1, 5):
        counts = rng.integers(1, 5, n)
        rows = counts + rng.integers(0, 3, n)
        offsets = _block_offsets(rows, closed)
        weights = rng.uniform(0.0, 10.0, offsets[-1])
        choice = np.zeros(n, dtype=np.int64)
        cost = _shortest_walk(weights, offsets, rows, counts, closed, choice)

        def walk(states):
            edges = n if closed else n - 1
            return sum(weights[offsets[e] + states[e] * rows[(e + 1) % n] + states[(e + 1) % n]]
                       for e in range(edges))

        best = min(walk(states) for states in itertools.product(*map(range, counts)))
        assert cost == pytest.approx(best, rel=1e-12)
        assert np.all(choice < counts) and walk(choice) == pytest.approx(cost, rel=1e-12)


def straight_run(count, spacing, angle):
    """``count`` points on a line at ``angle`` (rad), ``spacing`` apart, in order."""
    steps = np.arange(count)[:, None] * spacing
    return steps * np.array([math.cos(angle), math.sin(angle)]) + np.array([3.0, -2.0])


@pytest.mark.parametrize('spacing, angle', [(0.003, 0.3), (0.02, 1.9), (0.2, -2.4)])
def test_straight_runs_far_below_the_radius_get_their_straight_path(spacing, angle):
    """In order, collinear points cost their distance: no path is shorter, the line is one."""
    points = straight_run(6, spacing, angle)
    solution = solve_dtp(points, np.arange(6), closed=False, turning_radius=1.0)
    assert solution.cost == pytest.approx(5 * spacing, rel=1e-6)


@pytest.mark.parametrize('seed', range(4))
def test_nearly_straight_runs_far_below_the_radius_close_the_gap(seed):
    """Runs 0.003 rho apart with 10 % jitter: a tour within 0.1 % of the proven bound."""
    rng = np.random.default_rng(seed)
    points = straight_run(4, 0.003, rng.uniform(-3, 3)) + rng.normal(size=(4, 2)) * 3e-4
    solution = solve_dtp(points, np.arange(4), closed=False, gap_tolerance=1e-3)
    assert solution.cost <= 1.001 * solution.lower_bound
    legs = leg_lengths(points, np.arange(4), solution.headings, 1.0, False)
    assert sum(legs) == pytest.approx(solution.cost, rel=1e-9)


@pytest.mark.parametrize('n, closed, scale, seed', [
    (4, False, 0.05, 0), (5, True, 1.0, 1), (6, False, 3.0, 2), (5, True, 0.01, 3)])
def test_leg_heading_cost_is_the_best_tour_over_leg_headings(n, closed, scale, seed):
    """The dynamic programme equals brute force over every choice of the 3 leg headings."""
    points = np.random.default_rng(seed).normal(size=(n, 2)) * scale
    candidates = np.empty((n, 3))
    leg_headings(points, closed, candidates)
    legs = range(n) if closed else range(n - 1)
    best = min(sum(dubins_length((*points[i], candidates[i, choice[i]]),
                                 (*points[(i + 1) % n], candidates[(i + 1) % n,
                                                                   choice[(i + 1) % n]]))
                   for i in legs)
               for choice in itertools.product(range(3), repeat=n))
    cost = leg_heading_cost(points, closed)
    assert cost == pytest.approx(best, rel=1e-12, abs=1e-12)
    assert cost >= solve_dtp(points, np.arange(n), closed=closed).lower_bound - 1e-9
    # The tour's headings: one of each location's three, realising the cost.
    headings = np.empty(n)
    assert leg_heading_tour(points, closed, headings) == cost
    assert all(np.any(np.isclose(np.mod(candidates[i], 2 * math.pi), headings[i], atol=1e-12))
               for i in range(n))
    legs = leg_lengths(points, np.arange(n), headings, 1.0, closed)
    assert sum(legs) == pytest.approx(cost, rel=1e-9, abs=1e-12)


@pytest.mark.parametrize('turning_radius, closed', [(1.0, True), (0.4, False), (2.5, True)])
def test_headings_reproduce_the_cost(turning_radius, closed):
    """Re-evaluating the returned headings with dubins_length gives the reported cost."""
    points = random_instance(15, 2.0, seed=5)
    sequence = np.random.default_rng(9).permutation(15)
    solution = solve_dtp(points, sequence, turning_radius=turning_radius, closed=closed)
    legs = leg_lengths(points, sequence, solution.headings, turning_radius, closed)
    assert sum(legs) == pytest.approx(solution.cost, rel=1e-9)
    assert np.array_equal(solution.sequence, sequence)
    assert len(solution.headings) == 15
    assert np.all((0 <= solution.headings) & (solution.headings < 2 * math.pi))


def test_lower_bounds_at_every_cap_bracket_the_optimum():
    """Each k_max's bound is below the dense optimum and every cost; finer caps never lower it."""
    points = np.loadtxt(GDIP_N10)[:, 1:]
    sequence = np.arange(10)
    solutions = [solve_dtp(points, sequence, k_max=k_max, gap_tolerance=0.0)
                 for k_max in (1, 2, 4, 8, 16, 32, 64, 128, 256, 512, 1024)]
    reference = dense_optimum(points, sequence, 1.0, 360)
    best_bound = max(s.lower_bound for s in solutions)
    for solution in solutions:
        # lower bound <= optimum <= any feasible tour (the DP's, every run's own).
        assert solution.lower_bound <= reference + 1e-9
        assert solution.cost >= best_bound - 1e-9
    # A run to a finer cap repeats the coarser run's refinements first (no clock decides).
    bounds = [s.lower_bound for s in solutions]
    assert all(b2 >= b1 - 1e-12 for b1, b2 in zip(bounds, bounds[1:]))


@pytest.mark.parametrize('n, scale, seed', [(4, 1.0, 0), (4, 0.2, 1), (5, 3.0, 2), (6, 1.0, 3),
                                            (4, 8.0, 4)])
def test_open_lower_bound_is_below_the_dense_optimum(n, scale, seed):
    """Every training label's bound: open IRIS's bound <= the dense DP (k = 360) optimum."""
    points = np.random.default_rng(seed).normal(size=(n, 2)) * scale
    order = np.arange(n)
    solution = solve_dtp(points, order, closed=False, gap_tolerance=0.0)
    assert solution.lower_bound <= dense_optimum(points, order, 1.0, 360, closed=False) + 1e-9
    assert solution.cost <= dense_optimum(points, order, 1.0, 64, closed=False) + 1e-9


def test_open_and_closed_are_consistent():
    """The open DTP's lower bound is below the open part of the closed tour, and its cost."""
    points = random_instance(10, seed=11)
    sequence = np.arange(10)
    closed = solve_dtp(points, sequence, gap_tolerance=0.0, k_max=256)
    opened = solve_dtp(points, sequence, closed=False, gap_tolerance=0.0, k_max=256)
    closed_legs = leg_lengths(points, sequence, closed.headings, 1.0, True)
    assert opened.lower_bound <= sum(closed_legs[:-1]) + 1e-9
    assert opened.lower_bound <= opened.cost
    assert opened.cost <= sum(closed_legs[:-1]) * 1.01
    assert opened.cost < closed.cost
    assert not opened.closed and closed.closed


def test_gap_tolerance_and_time_limit_stop_early():
    """A loose tolerance stops on the gap; a tiny time limit still returns a feasible tour."""
    points = random_instance(60, seed=4)
    sequence = np.arange(60)
    loose = solve_dtp(points, sequence, gap_tolerance=0.05)
    assert loose.stop_reason == 'gap' and loose.gap <= 0.05
    hurried = solve_dtp(points, sequence, gap_tolerance=0.0, time_limit=1e-6)
    assert hurried.stop_reason == 'time_limit'
    assert hurried.lower_bound <= hurried.cost < math.inf
    legs = leg_lengths(points, sequence, hurried.headings, 1.0, True)
    assert sum(legs) == pytest.approx(hurried.cost, rel=1e-9)


def test_radius_scaling():
    """Scaling points and turning radius together scales cost and bound, headings unchanged."""
    points = random_instance(8, seed=6)
    base = solve_dtp(points, np.arange(8), gap_tolerance=0.0, k_max=64)
    scaled = solve_dtp(points * 3.0, np.arange(8), turning_radius=3.0, gap_tolerance=0.0,
                       k_max=64)
    assert scaled.cost == pytest.approx(3 * base.cost, rel=1e-9)
    assert scaled.lower_bound == pytest.approx(3 * base.lower_bound, rel=1e-9)


def test_degenerate_instances():
    """One point costs 0; two points, coincident and collinear points give valid tours."""
    one = solve_dtp([[2.0, 3.0]], [0])
    assert one.cost == 0.0 and one.lower_bound == 0.0 and len(one.headings) == 1
    two = solve_dtp([[0.0, 0.0], [5.0, 0.0]], [1, 0])
    assert 10.0 <= two.lower_bound <= two.cost
    assert two.cost == pytest.approx(sum(leg_lengths([[0, 0], [5, 0]], [1, 0], two.headings, 1.0,
                                                     True)))
    same = solve_dtp([[1.0, 1.0]] * 4, np.arange(4))
    assert same.cost == pytest.approx(0.0, abs=1e-9)
    for closed in (True, False):
        pair = solve_dtp([[1.0, 1.0]] * 2, [1, 0], closed=closed)
        assert pair.cost == pytest.approx(0.0, abs=1e-9) and pair.lower_bound <= pair.cost
    line = np.column_stack([np.arange(6.0) * 3, np.zeros(6)])
    collinear = solve_dtp(line, np.arange(6), gap_tolerance=0.0, k_max=256)
    assert 30.0 <= collinear.lower_bound <= collinear.cost
    opened = solve_dtp(line, np.arange(6), closed=False)
    assert opened.cost == pytest.approx(15.0, abs=1e-6)
    repeated = solve_dtp([[0.0, 0.0], [4.0, 1.0], [4.0, 1.0], [0.0, 3.0]], np.arange(4))
    assert repeated.lower_bound <= repeated.cost < math.inf


@pytest.mark.parametrize('points, sequence, kwargs, message', [
    ([[0, 0], [1, math.nan]], [0, 1], {}, 'point 1'),
    ([[0, 0], [1, math.inf]], [0, 1], {}, 'point 1'),
    (np.zeros((0, 2)), [], {}, 'empty'),
    ([[0, 0, 0]], [0], {}, 'shape'),
    ([[0, 0], [1, 1]], [0, 0], {}, 'permutation'),
    ([[0, 0], [1, 1]], [0, 1, 2], {}, 'each of the 2'),
    ([[0, 0], [1, 1]], [0.5, 1], {}, 'integer'),
    ([[0, 0], [1, 1]], [0, 1], {'turning_radius': -1}, 'turning_radius'),
    ([[0, 0], [1, 1]], [0, 1], {'k_max': 0}, 'k_max'),
    ([[0, 0], [1, 1]], [0, 1], {'gap_tolerance': -0.1}, 'gap_tolerance'),
    ([[0, 0], [1, 1]], [0, 1], {'time_limit': 0.0}, 'time_limit'),
])
def test_bad_input_raises(points, sequence, kwargs, message):
    """Bad points, sequences and parameters raise ValueError saying what is wrong."""
    with pytest.raises(ValueError, match=message):
        solve_dtp(points, sequence, **kwargs)


@pytest.mark.parametrize('closed', [False, True])
@pytest.mark.parametrize('k_max, gap_tolerance', [(1, 0.0), (16, 0.0), (64, 1e-2)])
def test_clock_free_and_timed_runs_agree(hard_instance, closed, k_max, gap_tolerance):
    """
    Without a clock IRIS runs as one numba loop; the timed run steps it from Python.

    Both are the same algorithm on the same kernels (only the clock checks differ), so
    they give the same bound, splits and tour; a seeded run is never longer than its
    seed.
    """
    n = len(hard_instance)
    sequence = np.random.default_rng(n).permutation(n)
    kwargs = {'closed': closed, 'k_max': k_max, 'gap_tolerance': gap_tolerance}
    free = solve_dtp(hard_instance, sequence, **kwargs)
    timed = solve_dtp(hard_instance, sequence, time_limit=1e6, **kwargs)
    assert free.lower_bound == pytest.approx(timed.lower_bound, rel=1e-12, abs=1e-12)
    assert free.cost == pytest.approx(timed.cost, rel=1e-12, abs=1e-12)
    assert (free.intervals, free.iterations, free.resolution, free.stop_reason) == \
        (timed.intervals, timed.iterations, timed.resolution, timed.stop_reason)
    start = np.random.default_rng(1).uniform(0.0, 2.0 * np.pi, n)
    seeded = solve_dtp(hard_instance, sequence, initial_headings=start, **kwargs)
    assert seeded.cost <= sum(leg_lengths(hard_instance, sequence, start, 1.0, closed)) + 1e-9


def test_a_deadline_costs_iris_no_gil():
    """
    IRIS with a deadline (the exact solver's) runs as fast beside a busy Python thread.

    It reads the clock every iteration: an object-mode block there took the GIL each
    time, waiting up to the switch interval (5 ms) while another thread ran Python: a
    5-target plan took 0.6-1.0 s beside a busy thread against 0.02-0.04 s alone.
    """
    points = random_instance(12, seed=4)
    unit = np.ascontiguousarray(points[np.random.default_rng(4).permutation(12)])
    free = np.tile([0.0, 2.0 * math.pi], (12, 1))

    def run():
        started = time.perf_counter()
        result = iris_kernel(unit, True, 1024, 0.0, np.empty(0), free, np.inf,
                             time.perf_counter() + 60.0)
        return time.perf_counter() - started, result

    alone, expected = run()
    busy = threading.Event()
    seconds = []

    def beside():
        seconds.append(run())
        busy.set()

    for _ in range(3):
        busy.clear()
        threading.Thread(target=beside).start()
        while not busy.is_set():
            pass  # Python bytecode: this thread holds the GIL but at the switches
        alone = min(alone, run()[0])
    assert all(result[0] == expected[0] and result[6] == expected[6] for _, result in seconds)
    # 0.58 s against 0.10 s with the GIL taken each iteration; the margin covers a machine
    # whose other core is busy (the two threads then share one).
    assert min(beside for beside, _ in seconds) < 4.0 * alone + 0.01
