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

"""Small sets are solved over every sequence, and a stalled search ends the plan early."""

import itertools
import math

import numpy as np
import pytest

from support import brute_force, leg_lengths
from wism_planner import plan_tour
from wism_planner.budget import Deadline, StopReason
from wism_planner.dubins import dubins_lengths
from wism_planner.exact import MAX_TARGETS, solve_exact
from wism_planner.problem import Problem
from wism_planner.solver import EA_METHODS

START = (0.3, -0.4, 2.0)
END_POSE = (1.5, 1.0, 4.0)
GAP = 1e-3


def assert_proven(tour, optimum):
    """Check the proof: cost (1 - gap) <= lower bound <= optimum <= dense optimum."""
    assert tour.stop_reason == StopReason.OPTIMAL
    assert tour.lower_bound <= optimum + 1e-9
    assert tour.cost * (1.0 - GAP) <= tour.lower_bound + 1e-9


@pytest.mark.parametrize('end', ['closed', 'open', END_POSE], ids=['closed', 'open', 'pose'])
@pytest.mark.parametrize('start', [None, START], ids=['no start', 'start'])
@pytest.mark.parametrize('n', [4, 6])
def test_a_small_set_is_optimal_over_every_sequence(n, start, end):
    points = np.random.default_rng(n).uniform(-1.5, 1.5, (n, 2))
    tour = plan_tour(points, time_limit=10.0, start=start, end=end, seed=0)
    # The dense optimum over every order is a feasible path's length: at least the optimum.
    assert_proven(tour, brute_force(points, start, end, None, k=36))
    assert tour.elapsed < 5.0


@pytest.mark.parametrize('method', EA_METHODS)
def test_every_search_method_solves_a_small_set_and_ends_early(method):
    points = np.random.default_rng(1).uniform(0.0, 3.0, (5, 2))
    tour = plan_tour(points, time_limit=20.0, method=method, seed=0)
    assert_proven(tour, brute_force(points, None, 'closed', None, k=48))
    assert tour.cost == pytest.approx(sum(leg_lengths(points, tour.sequence, tour.headings)))
    assert tour.elapsed < 5.0


def test_heading_intervals_are_kept_and_the_proof_holds_for_them():
    rng = np.random.default_rng(5)
    n = 5
    points = rng.uniform(-2.0, 2.0, (n, 2))
    intervals = np.column_stack([rng.uniform(0.0, 2.0 * math.pi, n), np.full(n, 0.8)])
    tour = plan_tour(points, time_limit=10.0, start=START, heading_intervals=intervals)
    offsets = np.mod(tour.headings - intervals[tour.sequence, 0], 2.0 * math.pi)
    assert np.all(offsets <= 0.8 + 1e-9)
    assert_proven(tour, brute_force(points, START, 'closed', intervals, k=24))


def test_fixed_headings_give_the_brute_force_atsp_optimum():
    rng = np.random.default_rng(9)
    n = 7
    poses = np.column_stack([rng.uniform(-3.0, 3.0, (n, 2)), rng.uniform(0.0, 6.0, n)])
    lengths = np.array([[0.0 if i == j else float(dubins_lengths(poses[i:i + 1],
                                                                 poses[j:j + 1], 1.0)[0])
                         for j in range(n)] for i in range(n)])
    optimum = min(sum(lengths[order[i], order[(i + 1) % n]] for i in range(n))
                  for order in itertools.permutations(range(n)) if order[0] == 0)
    tour = plan_tour(poses[:, :2], time_limit=10.0,
                     heading_intervals=np.column_stack([poses[:, 2], np.zeros(n)]))
    assert tour.cost == pytest.approx(optimum, rel=1e-9)
    assert tour.stop_reason == StopReason.OPTIMAL


def test_duplicates_are_merged_before_the_count():
    points = np.random.default_rng(2).uniform(0.0, 2.0, (MAX_TARGETS, 2))
    twice = np.vstack([points, points[:3]])
    tour = plan_tour(twice, time_limit=10.0)
    assert tour.stop_reason == StopReason.OPTIMAL
    assert len(tour.merged) == 3
    assert tour.elapsed < 5.0


def test_coincident_and_collinear_sets_are_proven():
    cluster = np.array([[0.0, 0.0], [0.01, 0.0], [0.0, 0.01], [0.01, 0.01], [0.005, 0.0]])
    line = np.column_stack([np.linspace(0.0, 10.0, 6), np.zeros(6)])
    for points in (cluster, line):
        tour = plan_tour(points, time_limit=10.0)
        assert_proven(tour, brute_force(points, None, 'closed', None, k=36))


def test_the_search_over_sequences_drops_only_what_cannot_win():
    # Every sequence left by a cutoff above the optimum holds the optimum's sequence.
    points = np.random.default_rng(4).uniform(0.0, 2.0, (6, 2))
    problem = Problem(points, 1.0, end='open')
    full = solve_exact(problem, Deadline(30.0))
    bounded = solve_exact(problem, Deadline(30.0), upper_bound=full.cost * 1.05)
    assert bounded.cost == pytest.approx(full.cost, rel=2 * GAP)
    assert bounded.sequences < full.sequences == math.factorial(6)
    # Nothing beats a bound below the optimum: no path, and the bound holds.
    none = solve_exact(problem, Deadline(30.0), upper_bound=full.lower_bound * 0.9)
    assert none.sequence is None and none.stop_reason == StopReason.OPTIMAL


def test_too_many_targets_are_refused():
    problem = Problem(np.random.default_rng(0).uniform(0, 5, (MAX_TARGETS + 1, 2)))
    with pytest.raises(ValueError, match='problem'):
        solve_exact(problem, Deadline(1.0))


@pytest.mark.parametrize('distance', [2.5, 3.5])
def test_a_proof_that_needs_more_than_the_budget_ends_in_time_with_a_valid_bound(distance):
    """
    Two targets 2.5-3.5 rho apart: IRIS's bound closes slowly (its gap halves per doubling).

    With a tenth of the default tolerance the proof needs more than the finest resolution
    (4096: 0.13 s here, 0.69 s before its walks' last step went only into their
    start); before, the refinement ran to it whatever the budget.
    """
    points = np.array([[0.0, 0.0], [distance, 0.0]])
    tour = plan_tour(points, time_limit=0.02, gap_tolerance=1e-4)
    assert tour.elapsed < 0.5
    assert tour.stop_reason == StopReason.TIME_LIMIT
    # The dense optimum is a feasible tour's length: at least the optimum.
    assert tour.lower_bound <= brute_force(points, None, 'closed', None, k=72) + 1e-9
    assert tour.cost == pytest.approx(sum(leg_lengths(points, tour.sequence, tour.headings)))
    assert tour.lower_bound <= tour.cost


def test_a_cancelled_small_set_still_returns_a_tour():
    points = np.random.default_rng(3).uniform(0.0, 1.0, (MAX_TARGETS, 2))
    tour = plan_tour(points, time_limit=10.0, should_stop=lambda: True)
    assert tour.stop_reason == StopReason.CANCELLED
    assert sorted(tour.sequence.tolist()) == list(range(MAX_TARGETS))
    assert tour.cost == pytest.approx(sum(leg_lengths(points, tour.sequence, tour.headings)))


@pytest.mark.parametrize('method', ['awism-ea', 'wism-ea'])
def test_a_stalled_search_ends_the_plan_early(method):
    points = np.random.default_rng(0).uniform(0.0, 10.0, (40, 2))
    stall = 0.4
    tour = plan_tour(points, time_limit=60.0, method=method, seed=0, stall_time=stall)
    assert tour.stop_reason == StopReason.STALLED
    assert tour.elapsed < 30.0
    assert not tour.warnings
    # The search ended once stall_time passed without a shorter tour: the last gap in
    # the history before the final IRIS is at least stall_time.
    times = [0.0] + [elapsed for elapsed, _ in tour.history]
    assert max(np.diff(times).max(), tour.elapsed - times[-1]) >= stall
    assert tour.cost == pytest.approx(sum(leg_lengths(points, tour.sequence, tour.headings)))


def test_a_cancel_stays_a_cancel_with_a_stall_time():
    points = np.random.default_rng(0).uniform(0.0, 10.0, (40, 2))
    tour = plan_tour(points, time_limit=60.0, stall_time=30.0, should_stop=lambda: True)
    assert tour.stop_reason == StopReason.CANCELLED


def test_stall_time_is_validated():
    with pytest.raises(ValueError, match='stall_time'):
        plan_tour([[0, 0], [1, 1]], time_limit=1.0, stall_time=-1.0)
