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
Every method outside the paper's box: degenerate geometry, tiny budgets, large n, cancel.

The promises checked: the run ends near ``time_limit`` (timing margins here only
guard against hangs; ``benchmarks/stress.py`` measures the figures), the tour is a
permutation whose reported cost is its length by the scalar Dubins formulas (checked
against OMPL in test_dubins), it is never longer than the first incumbent reported,
cancellation ends every phase promptly, and no child process outlives a call.
"""

import math
import threading
import time

import numpy as np
import pytest
from support import child_processes, euclidean_length, leg_lengths

from wism_planner.instances import random_instance
from wism_planner.solver import METHOD_PHASES, METHODS, plan_tour, warm_up

# Methods that report progress (the incumbent's true length); 'aa' and 'sa' are
# reference algorithms reported as they are.
ANYTIME = [m for m in METHODS if m not in ('aa', 'sa')]


@pytest.fixture(scope='module', autouse=True)
def kernels():
    for method in METHODS:
        warm_up(method)


def check_tour(points, tour, radius=1.0):
    assert sorted(tour.sequence) == list(range(len(points))) and tour.sequence[0] == 0
    assert np.all(np.isfinite(tour.headings))
    length = sum(leg_lengths(points, tour.sequence, tour.headings, radius))
    assert tour.cost == pytest.approx(length, rel=1e-9, abs=1e-12)
    if not math.isnan(tour.lower_bound):
        assert tour.lower_bound <= tour.cost * (1 + 1e-9) + 1e-12


def plan(points, method, time_limit, **kwargs):
    events = []
    t0 = time.perf_counter()
    tour = plan_tour(points, time_limit=time_limit, method=method, seed=0,
                     on_progress=events.append, **kwargs)
    return tour, time.perf_counter() - t0, events


@pytest.mark.parametrize('method', METHODS)
def test_degenerate_sets_give_valid_tours_within_the_budget(hard_instance, method):
    """Valid tour, budget held (hang guard), never longer than the first incumbent."""
    points = hard_instance
    tour, elapsed, events = plan(points, method, 0.2)
    check_tour(points, tour)
    assert elapsed < 0.2 + 1.0
    assert child_processes() == []
    if method in ANYTIME and events:
        first = next(e.best_cost for e in events if math.isfinite(e.best_cost))
        assert tour.cost <= first * (1 + 1e-12)


@pytest.mark.parametrize('method', METHODS)
@pytest.mark.parametrize('n, time_limit', [(1000, 0.05), (2000, 0.3)])
def test_large_sets_in_small_budgets(method, n, time_limit):
    """Thousands of targets in 50-300 ms: a valid tour, cut phases named in warnings."""
    points = random_instance(n, 1.0, seed=n)
    tour, elapsed, _ = plan(points, method, time_limit)
    assert sorted(tour.sequence) == list(range(n))
    assert elapsed < time_limit + 1.0
    assert child_processes() == []
    if tour.stop_reason == 'time_limit':
        assert tour.warnings or method in ('wism-ea', 'wiris-ea', 'iris-ea', 'awism-ea')


@pytest.mark.parametrize('n, density', [(2000, 1.0), (100, 100.0)])
def test_a_50_ms_plan_is_near_the_euclidean_baseline(n, density):
    """
    At 50 ms the default is within 1.5x LKH's Euclidean tour with IRIS headings (1 s).

    Bisector headings alone are 2x that at n = 2000, and at n = 100, d = 100 when the
    quick IRIS skipped its first upper bound on a pessimistic time guess.
    """
    points = random_instance(n, density, seed=n)
    reference = plan_tour(points, time_limit=1.0, method='baseline')
    tour, elapsed, _ = plan(points, 'awism-ea', 0.05)
    assert elapsed < 0.05 + 1.0
    assert tour.cost <= 1.5 * reference.cost


def test_the_default_at_5000_targets_holds_a_short_budget():
    """Five thousand targets in 0.5 s: our own Euclidean tour, never a random one."""
    points = random_instance(5000, 1.0, seed=4)
    tour, elapsed, events = plan(points, 'awism-ea', 0.5)
    assert elapsed < 0.5 + 1.0
    assert sorted(tour.sequence) == list(range(5000))
    # A random order's polygon alone (no turning) is ~ 0.52 side per leg: 26 times
    # the optimal Euclidean tour's ~ 0.7124 sqrt(n * area) (Beardwood-Halton-Hammersley).
    random_polygon = euclidean_length(points, np.random.default_rng(0).permutation(5000))
    assert tour.cost < 0.25 * random_polygon
    assert events[0].phase == 'construct'
    assert tour.cost <= min(e.best_cost for e in events)


def test_a_set_beyond_the_surrogate_keys_is_planned_by_the_default():
    """60,000 targets (the window keys hold at most 46,340): awism-ea plans them in budget."""
    points = random_instance(60000, 1.0, seed=5)
    tour, elapsed, _ = plan(points, 'awism-ea', 1.0)
    assert elapsed < 1.0 + 1.5
    assert np.array_equal(np.sort(tour.sequence), np.arange(60000))
    assert tour.cost >= euclidean_length(points, tour.sequence)
    with pytest.raises(ValueError, match='too many for the windowed surrogate'):
        plan_tour(points, time_limit=1.0, method='wism-ea')


CANCEL_CASES = [(method, phase) for method in METHODS
                for phase in METHOD_PHASES[method] or ('after 0.05 s', 'after 0.3 s')]


@pytest.mark.parametrize('method, phase', CANCEL_CASES)
def test_cancel_in_every_phase_ends_promptly(method, phase):
    """should_stop set when the run enters a phase: it returns quickly with a valid tour."""
    # The methods without phases are cancelled by a timer.  LKH's tour of 200 targets comes
    # in 0.3 s, of 300 in 0.9 s (before the later phases); 'aa' plans 200 in less than 0.3 s.
    timed = not METHOD_PHASES[method]
    n = 300 if timed else 200
    points = random_instance(n, 1.0, seed=5)
    stop = threading.Event()
    stopped_at = []

    def cancel():
        if not stop.is_set():
            stopped_at.append(time.perf_counter())
            stop.set()

    def on_progress(event):
        if event.phase == phase:
            cancel()

    timer = None
    if timed:
        timer = threading.Timer(float(phase.split()[1]), cancel)
        timer.start()
    # The EA's generation cap lets the run reach the final IRIS within seconds (exact
    # fitness with a small population).
    options = {}
    if method in ('wiris-ea', 'iris-ea'):
        options = {'max_generations': 2, 'population_size': 6, 'elite_size': 2}
    elif 'search' in METHOD_PHASES[method]:
        options = {'max_generations': 20}
    tour = plan_tour(points, time_limit=20.0, method=method, seed=0,
                     on_progress=on_progress, should_stop=stop.is_set, **options)
    returned = time.perf_counter()
    if timer is not None:
        timer.cancel()
    assert stopped_at, f'{method} never reached {phase}'
    assert sorted(tour.sequence) == list(range(n))
    assert child_processes() == []
    assert returned - stopped_at[0] < 0.1 + 0.5
    assert tour.stop_reason == 'cancelled'
