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

"""The vehicle's problem: a start pose, the end modes and heading intervals, by brute force."""

import itertools
import math
import time

import numpy as np
import pytest

from support import brute_force, chain_of, child_processes, dense_optimum
from wism_planner import plan_tour, solve_dtp, solver
from wism_planner.dubins import dubins_length
from wism_planner.problem import Problem
from wism_planner.solver import first_aid_tour, METHODS, warm_up

START = (0.3, -0.4, 2.0)
END_POSE = (1.5, 1.0, 4.0)
END_MODES = ('closed', 'open', END_POSE)
TWO_PI = 2.0 * math.pi


def path_legs(tour):
    """Return the Dubins length of every leg of the tour's path, by the scalar kernel."""
    locations, _ = chain_of(tour.points, None, tour.sequence, tour.start, tour.end)
    headings = list(tour.headings)
    if tour.start is not None:
        headings.insert(0, tour.start[2])
    if not isinstance(tour.end, str):
        headings.append(tour.end[2])
    m = len(locations)
    pairs = range(m) if tour.end == 'closed' else range(m - 1)
    return [dubins_length((*locations[i], headings[i]),
                          (*locations[(i + 1) % m], headings[(i + 1) % m]), 1.0)
            for i in pairs]


def assert_inside(headings, intervals):
    offsets = np.mod(np.asarray(headings) - intervals[:, 0], TWO_PI)
    inside = (offsets <= intervals[:, 1] + 1e-9) | (offsets >= TWO_PI - 1e-9)
    assert np.all(inside | (intervals[:, 1] >= TWO_PI)), (headings, intervals)


def assert_path(tour, intervals=None):
    """Check the path starts and ends where the problem says, its cost its legs' sum."""
    poses = tour.sample(0.05)
    first = tour.start if tour.start is not None else \
        (*tour.points[tour.sequence[0]], tour.headings[0])
    assert np.allclose(poses[0, :2], first[:2], atol=1e-9)
    assert math.isclose(poses[0, 2] % TWO_PI, first[2] % TWO_PI, abs_tol=1e-9) or \
        math.isclose(abs(poses[0, 2] % TWO_PI - first[2] % TWO_PI), TWO_PI, abs_tol=1e-9)
    if tour.end == 'closed':
        assert np.allclose(poses[-1, :2], poses[0, :2], atol=1e-6)
    elif tour.end == 'open':
        assert np.allclose(poses[-1, :2], tour.points[tour.sequence[-1]], atol=1e-6)
    else:
        assert np.allclose(poses[-1, :2], tour.end[:2], atol=1e-6)
    assert tour.cost == pytest.approx(sum(path_legs(tour)), rel=1e-9, abs=1e-9)
    assert sorted(tour.sequence.tolist()) == list(range(len(tour.points)))
    if intervals is not None:
        assert_inside(tour.headings, np.asarray(intervals)[tour.sequence])


@pytest.mark.parametrize('end', END_MODES, ids=['closed', 'open', 'pose'])
@pytest.mark.parametrize('start', [None, START], ids=['no start', 'start'])
@pytest.mark.parametrize('n', [1, 3])
def test_few_targets_are_solved_over_every_order(n, start, end):
    points = np.random.default_rng(n).uniform(-2.0, 2.0, (n, 2))
    tour = plan_tour(points, time_limit=5.0, start=start, end=end)
    assert_path(tour)
    optimum = brute_force(points, start, end, None)
    # IRIS stops at a 1e-3 gap; the dense optimum is feasible, so no shorter than the best.
    assert tour.cost <= optimum * (1.0 + 1e-3) + 1e-9
    assert tour.lower_bound <= optimum + 1e-9


@pytest.mark.parametrize('widths', [(0.0,), (0.4,), (1.6,), (0.0, 0.4, TWO_PI)],
                         ids=['fixed', 'narrow', 'wide', 'mixed'])
@pytest.mark.parametrize('end', END_MODES, ids=['closed', 'open', 'pose'])
def test_heading_intervals_hold_and_bound_the_dense_optimum(widths, end):
    rng = np.random.default_rng(7)
    n = 3
    points = rng.uniform(-2.0, 2.0, (n, 2))
    intervals = np.column_stack([rng.uniform(0.0, TWO_PI, n),
                                 np.resize(np.array(widths), n)])
    tour = plan_tour(points, time_limit=5.0, start=START, end=end,
                     heading_intervals=intervals)
    assert_path(tour, intervals)
    optimum = brute_force(points, START, end, intervals, k=48)
    assert tour.cost <= optimum * (1.0 + 1e-3) + 1e-9
    assert tour.lower_bound <= optimum + 1e-9


@pytest.mark.parametrize('start', [None, START], ids=['no start', 'start'])
@pytest.mark.parametrize('end', END_MODES, ids=['closed', 'open', 'pose'])
def test_fixed_headings_are_the_atsp_optimum(start, end):
    rng = np.random.default_rng(3)
    n = 6
    points = rng.uniform(-3.0, 3.0, (n, 2))
    headings = rng.uniform(0.0, TWO_PI, n)
    intervals = np.column_stack([headings, np.zeros(n)])
    tour = plan_tour(points, time_limit=5.0, start=start, end=end, heading_intervals=intervals)
    assert_path(tour, intervals)
    # With every heading fixed a path's length is a sum of known legs: try every order.
    best = math.inf
    for order in itertools.permutations(range(n)):
        locations, bounds = chain_of(points, intervals, order, start, end)
        m = len(locations)
        legs = range(m) if end == 'closed' else range(m - 1)
        best = min(best, sum(dubins_length((*locations[i], bounds[i, 0]),
                                           (*locations[(i + 1) % m], bounds[(i + 1) % m, 0]))
                             for i in legs))
    assert tour.cost == pytest.approx(best, rel=1e-9)


@pytest.mark.parametrize('end', END_MODES, ids=['closed', 'open', 'pose'])
def test_a_larger_set_plans_a_valid_path_not_longer_than_its_dense_headings(end):
    rng = np.random.default_rng(11)
    n = 12
    points = rng.uniform(-4.0, 4.0, (n, 2))
    intervals = np.column_stack([rng.uniform(0.0, TWO_PI, n), np.full(n, math.pi / 4)])
    tour = plan_tour(points, time_limit=1.5, seed=1, start=START, end=end,
                     heading_intervals=intervals)
    assert_path(tour, intervals)
    locations, bounds = chain_of(points, intervals, tour.sequence, START, end)
    dense = dense_optimum(locations, np.arange(len(locations)), 1.0, 48,
                          closed=end == 'closed', intervals=bounds)
    # The final IRIS ran to its gap or k_max: within 1 % of the dense headings' length.
    assert tour.cost <= dense * 1.01
    assert tour.lower_bound <= dense + 1e-9


@pytest.mark.parametrize('method', METHODS)
def test_every_method_plans_the_vehicle_path_within_budget(method):
    points = np.random.default_rng(5).uniform(-4.0, 4.0, (20, 2))
    # The budget check is for the plan, not for numba's first compile.
    warm_up(method)
    started = time.perf_counter()
    tour = plan_tour(points, time_limit=0.5, method=method, seed=2, start=START, end='open')
    assert time.perf_counter() - started < 0.5 + 1.0
    assert_path(tour)


def test_cancel_ends_a_vehicle_plan():
    points = np.random.default_rng(6).uniform(-8.0, 8.0, (200, 2))
    started = time.perf_counter()
    tour = plan_tour(points, time_limit=30.0, seed=1, start=START, end=END_POSE,
                     should_stop=lambda: time.perf_counter() - started > 0.3)
    assert time.perf_counter() - started < 0.3 + 0.5
    assert tour.stop_reason == 'cancelled'
    assert_path(tour)


def test_cancel_ends_the_heading_aware_atsp():
    # +- pi/8 on every target: the alternating ATSP and IRIS rounds (LKH in a child).
    # 250 targets: uncancelled, the plan ends on its own after 1.4 s here (150 ended in
    # 0.58 s, before the last cancel).
    rng = np.random.default_rng(8)
    n = 250
    points = rng.uniform(-12.0, 12.0, (n, 2))
    intervals = np.column_stack([rng.uniform(0.0, TWO_PI, n), np.full(n, math.pi / 4)])
    # The timing is the plan's, not numba's first compile.
    warm_up()
    for after in (0.05, 0.3, 0.6):
        started = time.perf_counter()
        tour = plan_tour(points, time_limit=30.0, seed=1, start=START, end='closed',
                         heading_intervals=intervals,
                         should_stop=lambda: time.perf_counter() - started > after)
        assert time.perf_counter() - started < after + 1.0
        assert tour.stop_reason == 'cancelled'
        assert_path(tour, intervals)
        assert child_processes() == []


def test_iris_lower_bound_holds_inside_intervals():
    rng = np.random.default_rng(2)
    for closed in (True, False):
        points = rng.uniform(-2.0, 2.0, (5, 2))
        intervals = np.column_stack([rng.uniform(0.0, TWO_PI, 5), [0.0, 0.3, 1.0, 3.0, 7.0]])
        solution = solve_dtp(points, [4, 2, 0, 1, 3], closed=closed, heading_intervals=intervals,
                             gap_tolerance=1e-4)
        dense = dense_optimum(points, [4, 2, 0, 1, 3], 1.0, 72, closed=closed,
                              intervals=intervals)
        assert solution.lower_bound <= dense + 1e-9
        assert solution.cost <= dense + 1e-9
        assert_inside(solution.headings, intervals[[4, 2, 0, 1, 3]])


def test_coincident_targets_with_other_headings_are_both_visited():
    points = np.array([[0.0, 0.0], [0.0, 0.0], [3.0, 0.0], [0.0, 3.0], [3.0, 3.0]])
    intervals = np.array([[0.0, 0.0], [math.pi, 0.0], [0.0, TWO_PI], [0.0, TWO_PI],
                          [0.0, TWO_PI]])
    tour = plan_tour(points, time_limit=1.0, seed=1, start=START, heading_intervals=intervals)
    assert tour.merged == ()
    assert_path(tour, intervals)


@pytest.mark.parametrize('arguments, name', [
    ({'start': (0.0, math.nan, 0.0)}, 'start'),
    ({'start': (0.0, 1.0)}, 'start'),
    ({'end': 'return'}, 'end'),
    ({'end': (1.0, 2.0, math.inf)}, 'end'),
    ({'heading_intervals': [[0.0, -0.1]] * 4}, 'heading_intervals'),
    ({'heading_intervals': [[0.0, 1.0]] * 3}, 'heading_intervals'),
    ({'heading_intervals': [[math.nan, 1.0]] * 4}, 'heading_intervals'),
])
def test_bad_vehicle_arguments_raise_naming_them(arguments, name):
    points = np.random.default_rng(0).uniform(-2.0, 2.0, (4, 2))
    with pytest.raises(ValueError, match=name):
        plan_tour(points, time_limit=1.0, **arguments)


def test_altitudes_ride_along_linear_in_arc_length():
    """Targets with z and a start pose with z: z at every target, linear along each leg."""
    rng = np.random.default_rng(4)
    points = np.column_stack([rng.uniform(-4.0, 4.0, (7, 2)), rng.uniform(3.0, 8.0, 7)])
    start = (0.0, 0.0, 1.0, 1.5)
    tour = plan_tour(points, time_limit=1.0, seed=1, start=start, end='open')
    step = 0.005
    poses = tour.sample(step)
    assert poses.shape[1] == 4
    assert tuple(poses[0]) == pytest.approx(start)
    # The locations in path order, found as rows (every location is a row, exactly).
    stops = [0] + [int(np.flatnonzero(np.all(poses[:, :2] == points[t, :2], axis=1))[0])
                   for t in tour.sequence]
    heights = [start[3]] + [points[t, 2] for t in tour.sequence]
    assert stops == sorted(stops) and stops[-1] == len(poses) - 1
    for (a, b), (za, zb) in zip(zip(stops, stops[1:]), zip(heights, heights[1:])):
        leg = poses[a:b + 1]
        along = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(leg[:, :2], axis=0).T))])
        # The polyline of poses 5 mm apart is the arc to well within a millimetre.
        np.testing.assert_allclose(leg[:, 3], za + (zb - za) * along / along[-1], atol=2e-3)
    flat = plan_tour(points[:, :2], time_limit=0.5, seed=1)
    assert flat.sample(0.1).shape[1] == 3 and flat.altitudes is None


@pytest.mark.parametrize('tolerance', [math.pi / 8, math.pi / 2])
def test_a_tolerance_is_never_longer_than_the_fixed_headings_of_its_order(tolerance):
    rng = np.random.default_rng(9)
    n = 30
    points = rng.uniform(-6.0, 6.0, (n, 2))
    headings = rng.uniform(0.0, TWO_PI, n)
    intervals = np.column_stack([headings - tolerance, np.full(n, 2.0 * tolerance)])
    tour = plan_tour(points, time_limit=1.0, seed=1, start=START, end='open',
                     heading_intervals=intervals)
    assert_path(tour, intervals)
    poses = [START] + [(*points[t], headings[t]) for t in tour.sequence]
    fixed = sum(dubins_length(a, b) for a, b in zip(poses, poses[1:]))
    assert tour.cost <= fixed + 1e-9


@pytest.mark.parametrize('start', [None, START], ids=['no start', 'start'])
@pytest.mark.parametrize('end', END_MODES, ids=['closed', 'open', 'pose'])
def test_leg_weights_are_the_legs_of_every_path(start, end):
    rng = np.random.default_rng(12)
    n = 6
    points = rng.uniform(-3.0, 3.0, (n, 2))
    intervals = np.column_stack([rng.uniform(0.0, TWO_PI, n), [0.0, 0.0, 0.5, 1.5, 7.0, 7.0]])
    problem = Problem(points, start=start, end=end, heading_intervals=intervals)
    headings = rng.uniform(0.0, TWO_PI, n)
    weights = problem.leg_weights(headings)
    depot = end != 'closed' or start is not None
    assert weights.shape == (n + depot, n + depot)
    for order in itertools.permutations(range(n)):
        cities = list(order) + [n] * depot
        through = sum(weights[a, b] for a, b in zip(cities, cities[1:] + cities[:1]))
        locations, _ = chain_of(points, None, order, start, end)
        poses = [(*xy, h) for xy, h in zip(locations, ([start[2]] if start else []) +
                                           list(headings[list(order)]) +
                                           ([] if isinstance(end, str) else [end[2]]))]
        legs = list(zip(poses, poses[1:] + poses[:1]))
        if end != 'closed':
            legs = legs[:-1]
        assert through == pytest.approx(sum(dubins_length(a, b) for a, b in legs), rel=1e-9)
    chords = problem.leg_weights()
    # Free ends: a leg along its chord is the straight line; fixed ends: the poses' leg.
    assert chords[4, 5] == pytest.approx(math.dist(points[4], points[5]), rel=1e-12)
    assert chords[0, 1] == pytest.approx(dubins_length((*points[0], intervals[0, 0]),
                                                       (*points[1], intervals[1, 0])), rel=1e-9)


@pytest.mark.parametrize('end', ['closed', 'open'])
def test_one_way_rows_are_driven_the_way_their_headings_point(end):
    # Four rows of targets that must all be crossed eastwards (+- pi/8), 3 turning radii
    # apart, in shuffled input order: the row-by-row path (each row east, then back to
    # the next row's west end) is feasible, so the plan must be no longer; a
    # Euclidean order drives every other row westwards, a loop at each of its targets.
    rows, columns = 4, 7
    grid = np.array([(2.0 * c, 3.0 * r) for r in range(rows) for c in range(columns)])
    shuffle = np.random.default_rng(4).permutation(len(grid))
    points = grid[shuffle]
    tolerance = math.pi / 8
    intervals = np.column_stack([np.full(len(grid), -tolerance),
                                 np.full(len(grid), 2.0 * tolerance)])
    tour = plan_tour(points, time_limit=2.0, seed=3, end=end, heading_intervals=intervals)
    assert_path(tour, intervals)
    poses = [(*grid[k], 0.0) for k in range(len(grid))]
    legs = list(zip(poses, poses[1:] + poses[:1]))
    if end == 'open':
        legs = legs[:-1]
    row_by_row = sum(dubins_length(a, b) for a, b in legs)
    assert tour.cost <= row_by_row + 1e-9


@pytest.mark.parametrize('end', END_MODES, ids=['closed', 'open', 'pose'])
@pytest.mark.parametrize('start', [None, START], ids=['no start', 'start'])
@pytest.mark.parametrize('n, lkh', [(1, True), (2, True), (3, True), (12, True), (40, True),
                                    (40, False)],
                         ids=['1', '2', '3', '12', '40', '40 without LKH'])
def test_a_first_aid_plan_is_a_valid_path_of_every_shape(n, lkh, start, end, monkeypatch):
    """Interpreted, no search: still the problem's path, its cost its legs' sum, in budget."""
    if not lkh:
        # A Hilbert curve's order instead.
        monkeypatch.setattr(solver, 'lkh_available', lambda: False)
    rng = np.random.default_rng(n)
    points = rng.uniform(-3.0, 3.0, (n, 2))
    tour = first_aid_tour(points, time_limit=1.0, start=start, end=end)
    assert_path(tour)
    assert tour.method == 'first-aid' and tour.stop_reason == 'done'
    assert math.isnan(tour.lower_bound) and tour.warnings == (solver.FIRST_AID_WARNING,)
    assert tour.elapsed <= 1.0 + 0.5


@pytest.mark.parametrize('end', END_MODES, ids=['closed', 'open', 'pose'])
def test_a_first_aid_plan_keeps_intervals_duplicates_and_altitudes(end):
    """Fixed, narrow and free headings, targets 0.01 apart and twins, z: all as plan_tour."""
    rng = np.random.default_rng(3)
    base = rng.uniform(-3.0, 3.0, (10, 2))
    cluster = base[0] + 0.01 * np.arange(6)[:, None] * np.array([[1.0, 0.0]])
    points = np.vstack([base, cluster, base[:3]])
    intervals = np.column_stack([rng.uniform(0.0, TWO_PI, len(points)),
                                 rng.choice([0.0, 0.4, TWO_PI], len(points))])
    intervals[-3:] = intervals[:3]
    tour = first_aid_tour(points, time_limit=1.0, start=START, end=end,
                          heading_intervals=intervals)
    assert_path(tour, intervals)
    assert {duplicate for duplicate, _ in tour.merged} == {16, 17, 18}
    lifted = first_aid_tour(np.column_stack([points, np.arange(len(points))]), time_limit=1.0,
                            end=end)
    assert lifted.sample(0.1).shape[1] == 4


def test_a_large_first_aid_plan_keeps_its_budget():
    """2000 targets in 0.5 s: the interpreted steps the budget cannot afford are left out."""
    points = np.random.default_rng(5).uniform(-40.0, 40.0, (2000, 2))
    started = time.perf_counter()
    tour = first_aid_tour(points, time_limit=0.5, start=START, end='open')
    assert time.perf_counter() - started <= 0.5 + 0.5
    assert_path(tour)


def test_a_first_aid_plan_stops_its_lkh_child_on_should_stop():
    """A stop while LKH runs ends it at once: a valid path still, no child left."""
    points = np.random.default_rng(6).uniform(-30.0, 30.0, (1500, 2))
    started = time.perf_counter()
    tour = first_aid_tour(points, time_limit=60.0,
                          should_stop=lambda: time.perf_counter() - started > 0.3)
    assert time.perf_counter() - started <= 0.3 + 2.0
    assert_path(tour)
    assert child_processes() == []
