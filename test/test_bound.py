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

"""The DTSP lower bound never exceeds a tour: brute force, the planners, degenerate sets."""

import itertools
import math
from pathlib import Path
import time

import numpy as np
import pytest

from support import dense_optimum
from wism_planner import dtsp_lower_bound, plan_tour
from wism_planner.bound import LowerBound

GDIP_N10 = Path(__file__).resolve().parent / 'data' / 'gdip-n10.txt'
RNG = np.random.default_rng(21)
SHAPES = {
    'random': RNG.uniform(-3.0, 3.0, (5, 2)),
    'collinear': np.column_stack([np.linspace(0.0, 6.0, 5), np.zeros(5)]),
    'cluster': RNG.uniform(0.0, 0.01, (5, 2)),
    'coincident pairs': np.array([[0.0, 0.0], [0.0, 0.0], [2.0, 1.0], [2.0, 1.0], [-1.0, 2.5]]),
    'two groups': np.vstack([RNG.uniform(0.0, 0.01, (3, 2)), RNG.uniform(5.0, 5.01, (2, 2))]),
}


def brute_force_optimum(points, turning_radius=1.0, k=90):
    """Return the shortest tour over every sequence (from target 0) at k headings a target."""
    n = len(points)
    best = math.inf
    for rest in itertools.permutations(range(1, n)):
        if n > 2 and rest[0] > rest[-1]:
            continue  # a reversal: the same tours driven the other way round
        best = min(best, dense_optimum(points, [0, *rest], turning_radius, k))
    return best


@pytest.mark.parametrize('name', list(SHAPES))
@pytest.mark.parametrize('turning_radius', [1.0, 2.5])
def test_the_bound_never_exceeds_the_brute_force_optimum(name, turning_radius):
    points = SHAPES[name] * turning_radius
    bound = dtsp_lower_bound(points, time_limit=1.0, turning_radius=turning_radius)
    optimum = brute_force_optimum(points, turning_radius)
    # The dense optimum is a feasible tour: at least the true optimum.
    assert 0.0 <= bound.value <= optimum * (1.0 + 1e-9) + 1e-12
    assert isinstance(bound, LowerBound) and bound.levels >= 1


def test_two_targets_are_bounded_tightly():
    # With two targets every circulation of the relaxation is a pair of legs out and
    # back: refined intervals bring the bound to the optimum.
    points = np.array([[0.0, 0.0], [3.0, 1.0]])
    bound = dtsp_lower_bound(points, time_limit=3.0)
    optimum = brute_force_optimum(points, k=360)
    assert optimum * 0.98 <= bound.value <= optimum * (1.0 + 1e-9)


@pytest.mark.parametrize('n, density', [(10, 1.0), (30, 1.0), (30, 0.1), (30, 10.0)])
def test_the_bound_never_exceeds_a_planned_tour_and_beats_nothing_trivially(n, density):
    side = math.sqrt(n / density)
    points = np.random.default_rng(n).uniform(0.0, side, (n, 2))
    tour = plan_tour(points, time_limit=1.0, seed=1)
    bound = dtsp_lower_bound(points, time_limit=2.0)
    assert bound.value <= tour.cost
    # Any closed tour through two points is at least twice their distance.
    far = max(math.dist(a, b) for a, b in itertools.combinations(points, 2))
    assert bound.value >= 2.0 * far * (1.0 - 1e-9)


def test_the_gdip_instance_is_bounded_below_its_tours():
    points = np.loadtxt(GDIP_N10)[:, 1:]
    bound = dtsp_lower_bound(points, time_limit=3.0)
    file_order = dense_optimum(points, np.arange(len(points)), 1.0, 72)
    planned = plan_tour(points, time_limit=1.0, seed=1)
    assert bound.value <= min(file_order, planned.cost)


def test_degenerate_sets():
    assert dtsp_lower_bound([[1.0, 2.0]], time_limit=1.0).value == 0.0
    same = dtsp_lower_bound(np.zeros((6, 2)), time_limit=1.0)
    # A tour through one point six times can have length 0.
    assert 0.0 <= same.value <= 1e-9


def test_the_budget_and_a_cancel_are_held():
    points = np.random.default_rng(4).uniform(0.0, 10.0, (60, 2))
    dtsp_lower_bound(points[:5], time_limit=0.5)
    started = time.perf_counter()
    bound = dtsp_lower_bound(points, time_limit=1.0)
    assert time.perf_counter() - started < 1.0 + 0.75
    assert bound.stop_reason == 'time_limit' and bound.value > 0.0
    started = time.perf_counter()
    bound = dtsp_lower_bound(points, time_limit=30.0,
                             should_stop=lambda: time.perf_counter() - started > 0.3)
    assert time.perf_counter() - started < 0.3 + 0.75
    assert bound.stop_reason == 'cancelled'


@pytest.mark.parametrize('arguments, name', [
    ({'points': [[0.0, 0.0], [math.nan, 1.0]]}, 'points'),
    ({'points': np.zeros((0, 2))}, 'points'),
    ({'time_limit': 0.0}, 'time_limit'),
    ({'time_limit': -1.0}, 'time_limit'),
    ({'turning_radius': 0.0}, 'turning_radius'),
    ({'seed': -1}, 'seed'),
])
def test_bad_input_raises_naming_the_argument(arguments, name):
    keywords = {'points': [[0.0, 0.0], [1.0, 1.0]], 'time_limit': 1.0, **arguments}
    with pytest.raises(ValueError, match=name):
        dtsp_lower_bound(keywords.pop('points'), **keywords)


def test_the_gap_says_how_far_from_optimal_a_tour_can_be():
    bound = LowerBound(80.0, 'gtsp-lp', 1, 4, 1.0, 'time_limit', 1.0)
    assert bound.gap(100.0) == pytest.approx(0.25)
    assert bound.gap(80.0) == 0.0
