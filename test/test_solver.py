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


import json
import math
import threading
import time

import numpy as np
import pytest

from support import dense_optimum, leg_lengths
from wism_planner.budget import StopReason
from wism_planner.dtp import solve_dtp
from wism_planner.etsp import etsp_sequence
from wism_planner.instances import random_instance
from wism_planner.methods import Run
from wism_planner.parameters import PlanParameters
from wism_planner.problem import Problem
from wism_planner.solver import METHODS, PHASES, plan_tour, TICK_SECONDS, warm_up


@pytest.mark.parametrize('method', METHODS)
def test_every_method_returns_a_consistent_tour(method):
    """A permutation from 0, headings whose closed tour has the reported cost."""
    points = random_instance(12, 1.0, seed=1)
    options = {}
    if method.endswith('-ea'):
        options = {'max_generations': 20 if 'wism' in method else 2}
    if method == 'sa':
        options = {'samples': 4}
    tour = plan_tour(points, time_limit=30.0, method=method, seed=1, **options)
    assert tour.sequence[0] == 0 and sorted(tour.sequence) == list(range(12))
    assert tour.cost == pytest.approx(sum(leg_lengths(points, tour.sequence, tour.headings)),
                                      rel=1e-9)
    if not math.isnan(tour.lower_bound):
        assert tour.lower_bound <= tour.cost + 1e-9
    poses = tour.sample(0.2)
    np.testing.assert_allclose(poses[0, :2], points[0])
    np.testing.assert_allclose(poses[-1, :2], points[0])
    record = tour.to_dict(step=0.5)
    assert record['method'] == method and len(record['path']) > 12


@pytest.mark.parametrize('n, scale', [(2, 1.0), (3, 1.0), (3, 0.1), (2, 5.0)])
def test_small_instances_are_solved_without_the_ea(n, scale):
    """2 and 3 targets: one sequence up to reversal; IRIS brackets the dense optimum."""
    points = np.random.default_rng(n).normal(size=(n, 2)) * scale
    tour = plan_tour(points, time_limit=5.0)
    assert tour.generations == 0 and tour.stop_reason == 'optimal'
    reference = dense_optimum(points, tour.sequence, 1.0, 360)
    assert tour.lower_bound <= reference + 1e-9
    assert tour.cost <= dense_optimum(points, tour.sequence, 1.0, 64) + 1e-9
    assert tour.cost <= reference * 1.001 + 1e-9


def test_one_target_is_exact():
    tour = plan_tour([[1.0, 2.0]], time_limit=1.0)
    assert tour.cost == 0.0 and tour.stop_reason == 'exact'


def test_duplicates_are_merged_and_visited_together():
    """A repeated target is reported and visited right after its twin, same heading."""
    base = random_instance(8, 1.0, seed=4)
    points = np.vstack([base, base[[2, 5]]])
    tour = plan_tour(points, time_limit=10.0, method='baseline')
    assert tour.merged == ((8, 2), (9, 5))
    seq = list(tour.sequence)
    assert sorted(seq) == list(range(10))
    for duplicate, kept in tour.merged:
        at = seq.index(kept)
        assert seq[at + 1] == duplicate
        assert tour.headings[at + 1] == tour.headings[at]
    single = plan_tour(base, time_limit=10.0, method='baseline')
    assert tour.cost == pytest.approx(single.cost, rel=1e-9)


def test_bad_input_raises_value_errors_naming_the_problem():
    """Empty, non-finite, unknown methods and options, bad values."""
    points = random_instance(6, 1.0, seed=2)
    with pytest.raises(ValueError, match='empty'):
        plan_tour(np.zeros((0, 2)), time_limit=1.0)
    bad = points.copy()
    bad[4, 1] = np.inf
    with pytest.raises(ValueError, match='point 4'):
        plan_tour(bad, time_limit=1.0)
    with pytest.raises(ValueError, match='point 3'):
        plan_tour(np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0], [1e154, 0.0]]),
                  time_limit=1.0)
    with pytest.raises(ValueError, match='method'):
        plan_tour(points, time_limit=1.0, method='genetic')
    with pytest.raises(ValueError, match='unknown option'):
        plan_tour(points, time_limit=1.0, population=5)
    for options in ({'time_limit': 0.0}, {'time_limit': float('nan')},
                    {'time_limit': 1.0, 'turning_radius': -1.0},
                    {'time_limit': 1.0, 'elite_size': 100},
                    {'time_limit': 1.0, 'k_max': 0}, {'time_limit': 1.0, 'max_generations': 0}):
        with pytest.raises(ValueError):
            plan_tour(points, **options)


def test_seeds_and_numpy_scalars_are_validated_by_name():
    """Bad seeds name 'seed'; numpy integers and floats are accepted as numbers."""
    points = random_instance(6, 1.0, seed=2)
    for seed in (-1, 1.5, 'abc', True):
        with pytest.raises(ValueError, match='seed'):
            plan_tour(points, time_limit=1.0, seed=seed)
    tour = plan_tour(points, time_limit=1.0, seed=np.int64(3), max_generations=2,
                     mutation_probability=np.float32(0.5))
    assert sorted(tour.sequence) == list(range(6))
    with pytest.raises(ValueError, match='mutation_probability'):
        plan_tour(points, time_limit=1.0, mutation_probability=np.float64(1.5))


def test_seeded_runs_with_an_evaluation_budget_are_reproducible():
    """Same seed and budget, same tour; another seed explores differently."""
    points = random_instance(40, 1.0, seed=5)
    runs = [plan_tour(points, time_limit=60.0, seed=seed, max_evaluations=20000)
            for seed in (7, 7, 8)]
    np.testing.assert_array_equal(runs[0].sequence, runs[1].sequence)
    assert runs[0].cost == runs[1].cost and runs[0].evaluations == 20000
    assert not np.array_equal(runs[0].sequence, runs[2].sequence)


def test_time_limit_is_the_whole_budget():
    """The EA leaves room for the final IRIS: the run ends near the limit, not after it."""
    points = random_instance(100, 1.0, seed=6)
    plan_tour(points, time_limit=0.3, seed=0)  # JIT warm-up
    t0 = time.perf_counter()
    tour = plan_tour(points, time_limit=1.0, seed=0)
    elapsed = time.perf_counter() - t0
    assert tour.stop_reason == 'time_limit' and tour.generations > 0
    # The promise is max(5 %, 50 ms) (benchmarks/stress.py measures it); this guards
    # against overruns with room for a shared machine.
    assert elapsed < 1.0 + 0.25


def test_cancellation_returns_promptly_with_the_best_so_far():
    """should_stop ends the EA within milliseconds; the tour is still complete."""
    points = random_instance(100, 1.0, seed=7)
    warm_up()  # compiling the kernels is not part of the cancel's latency
    cancel = threading.Event()
    threading.Timer(0.3, cancel.set).start()
    t0 = time.perf_counter()
    tour = plan_tour(points, time_limit=30.0, seed=0, should_stop=cancel.is_set)
    assert tour.stop_reason == 'cancelled'
    assert time.perf_counter() - t0 < 0.3 + 2.0
    assert sorted(tour.sequence) == list(range(100))


@pytest.mark.parametrize('cancelled', [False, True], ids=['time_limit', 'cancelled'])
def test_two_threads_leave_no_search_thread_behind(cancelled):
    """
    With threads=2 the local search's second trajectory ends with the plan.

    Run to its limit, or cancelled once the local search on true lengths runs: the plan
    ends in time, its tour is complete and no search thread outlives it.
    """
    points = random_instance(100, 10.0, seed=9)
    warm_up()
    cancel = threading.Event()
    cancel_at = []
    searching = []

    def on_progress(progress):
        searching.append(any(t.name == 'wism_local_search' for t in threading.enumerate()))
        if cancelled and progress.phase == 'memetic' and not cancel_at:
            cancel_at.append(time.perf_counter() + 0.2)
            threading.Timer(0.2, cancel.set).start()

    t0 = time.perf_counter()
    tour = plan_tour(points, time_limit=1.5, seed=2, threads=2, on_progress=on_progress,
                     should_stop=cancel.is_set)
    end = time.perf_counter()
    assert sorted(tour.sequence) == list(range(100))
    # The second trajectory ran during the plan, and ended with it.
    assert any(searching)
    assert not [t for t in threading.enumerate() if t.name == 'wism_local_search']
    if cancelled:
        assert cancel.is_set() and tour.stop_reason == 'cancelled'
        assert end - cancel_at[0] < 1.0
    else:
        assert tour.stop_reason == 'time_limit'
        assert end - t0 < 1.5 + 0.5


def test_progress_reports_the_incumbent_true_length():
    """best_cost never rises, phases come in order, and it ends at the tour's true length."""
    points = random_instance(50, 1.0, seed=8)
    events = []
    tour = plan_tour(points, time_limit=60.0, seed=0, max_generations=200,
                     on_progress=events.append)
    costs = [event.best_cost for event in events]
    assert len(events) >= 2
    assert all(b <= a for a, b in zip(costs, costs[1:]))
    phases = [PHASES.index(event.phase) for event in events]
    assert phases == sorted(phases) and events[-1].phase == 'final'
    assert all(b.evaluations >= a.evaluations for a, b in zip(events, events[1:]))
    # The length by the scalar Dubins formula (checked against OMPL in test_dubins).
    length = sum(leg_lengths(points, tour.sequence, tour.headings))
    assert costs[-1] == pytest.approx(length, rel=1e-9) == tour.cost


def test_wism_ea_beats_the_baseline_at_unit_density():
    """Our planner's reason to exist: shorter tours than ETSP + IRIS (paper: C_r ~ 0.6)."""
    points = random_instance(25, 1.0, seed=9)
    baseline = plan_tour(points, time_limit=10.0, method='baseline')
    tour = plan_tour(points, time_limit=60.0, seed=0, max_evaluations=200000)
    assert tour.cost / baseline.cost < 0.8


@pytest.mark.parametrize('step', [0.05, 0.3])
def test_sampled_path_follows_the_legs_at_the_step(step):
    """Poses step apart along the path: chords <= step, total ~ cost, yaw along travel."""
    points = random_instance(15, 1.0, seed=9)
    tour = plan_tour(points, time_limit=5.0, method='baseline', turning_radius=0.8)
    poses = tour.sample(step)
    chords = np.hypot(*np.diff(poses[:, :2], axis=0).T)
    # A pose per step of arc (a chord is never longer than its arc), shorter at targets.
    assert np.all(chords <= step + 1e-9)
    # Chords of arcs s on radius r are 2 r sin(s / 2 r) >= s (1 - s^2 / 24 r^2).
    assert tour.cost * (1 - step ** 2 / (24 * 0.8 ** 2)) - 1e-9 <= chords.sum() <= tour.cost
    travel = np.arctan2(*np.diff(poses[:, :2], axis=0).T[::-1])
    turn = np.abs((travel - poses[:-1, 2] + np.pi) % (2 * np.pi) - np.pi)
    # The chord's direction is the yaw turned by half the arc's angle at most.
    moving = chords > 1e-9
    assert np.all(turn[moving] <= step / (2 * 0.8) + 1e-6)
    for target, heading in zip(points[tour.sequence], tour.headings):
        at = np.argmin(np.hypot(*(poses[:, :2] - target).T))
        assert np.hypot(*(poses[at, :2] - target)) < 1e-9
        assert abs((poses[at, 2] - heading + np.pi) % (2 * np.pi) - np.pi) < 1e-9
    assert np.all((-np.pi <= poses[:, 2]) & (poses[:, 2] < np.pi))


def test_paper_timing_runs_the_ea_for_the_whole_limit_then_iris_to_the_gap():
    """The paper's protocol: the limit is the EA's, the final IRIS runs to its tolerance."""
    points = random_instance(30, 1.0, seed=10)
    tour = plan_tour(points, time_limit=0.5, method='wism-ea', seed=1, paper_timing=True,
                     gap_tolerance=0.02)
    assert tour.elapsed >= 0.5 and tour.gap <= 0.02
    with pytest.raises(ValueError, match='paper_timing'):
        plan_tour(points, time_limit=0.5, method='wism-ea', paper_timing='yes')


@pytest.mark.parametrize('tolerance', [0.0, 0.05])
def test_gap_tolerance_bounds_the_final_gap(tolerance):
    points = random_instance(20, 1.0, seed=11)
    tour = plan_tour(points, time_limit=20.0, method='baseline', k_max=256,
                     gap_tolerance=tolerance)
    assert tour.gap <= max(tolerance, 0.0) or tour.stop_reason == 'k_max'
    assert tour.lower_bound <= dense_optimum(points, tour.sequence, 1.0, 180) + 1e-9
    with pytest.raises(ValueError, match='gap_tolerance'):
        plan_tour(points, time_limit=1.0, method='baseline', gap_tolerance=-0.1)


def test_a_tiny_cache_gives_the_same_run():
    """The window table only caches: 4 slots or 2^20, the same seeded run."""
    points = random_instance(30, 1.0, seed=12)
    runs = [plan_tour(points, time_limit=60.0, method='wism-ea', seed=2,
                      max_evaluations=3000, cache_size=size) for size in (4, 1 << 20)]
    np.testing.assert_array_equal(runs[0].sequence, runs[1].sequence)
    assert runs[0].estimate == runs[1].estimate
    with pytest.raises(ValueError, match='cache_size'):
        plan_tour(points, time_limit=1.0, method='wism-ea', cache_size=0)


def test_fitness_k_max_sets_the_windowed_iris_resolution():
    """The same seeded WIRIS-EA run at k_max 4 and 16 estimates differently; 0 is refused."""
    points = random_instance(12, 1.0, seed=13)
    runs = [plan_tour(points, time_limit=60.0, method='wiris-ea', seed=3, fitness_k_max=k,
                      max_generations=2, population_size=6, elite_size=2) for k in (4, 16)]
    assert [run.parameters['fitness_k_max'] for run in runs] == [4, 16]
    assert runs[0].estimate != runs[1].estimate
    with pytest.raises(ValueError, match='fitness_k_max'):
        plan_tour(points, time_limit=1.0, method='wiris-ea', fitness_k_max=0)


@pytest.mark.parametrize('method', ['wiris-ea', 'iris-ea'])
def test_fitness_threads_only_share_the_work(method):
    """A capped exact-fitness EA run is the same on 1 and 2 threads; 0 threads is refused."""
    points = random_instance(14, 1.0, seed=14)
    runs = [plan_tour(points, time_limit=60.0, method=method, seed=4, fitness_threads=threads,
                      max_generations=3, population_size=8, elite_size=2)
            for threads in (1, 2)]
    np.testing.assert_array_equal(runs[0].sequence, runs[1].sequence)
    assert runs[0].estimate == runs[1].estimate
    assert runs[0].evaluations == runs[1].evaluations == 8 * 4
    with pytest.raises(ValueError, match='fitness_threads'):
        plan_tour(points, time_limit=1.0, method=method, fitness_threads=0)


@pytest.mark.parametrize('method, options, search', [
    ('awism-ea', {'max_generations': 5}, StopReason.GENERATIONS),
    ('wism-ea', {'max_evaluations': 2000}, StopReason.EVALUATIONS),
    ('baseline', {}, None),
    ('aa', {}, StopReason.DONE),
])
def test_stop_reasons_are_named_per_phase(method, options, search):
    """The search's and the final IRIS's reasons apart; the run's follows the documented rule."""
    points = random_instance(20, 1.0, seed=14)
    tour = plan_tour(points, time_limit=30.0, method=method, seed=1, **options)
    assert tour.search_stop_reason == search
    if method == 'aa':
        assert tour.final_stop_reason is None and tour.stop_reason == StopReason.DONE
    else:
        assert tour.final_stop_reason in (StopReason.GAP, StopReason.K_MAX)
        assert tour.stop_reason == (search or tour.final_stop_reason)
    record = json.loads(json.dumps(tour.to_dict()))
    assert record['stop_reason'] == str(tour.stop_reason) == tour.stop_reason.value
    assert plan_tour([[1.0, 2.0]], time_limit=1.0).stop_reason == StopReason.EXACT


def test_a_cut_run_says_time_limit_or_cancelled():
    points = random_instance(200, 1.0, seed=15)
    tour = plan_tour(points, time_limit=0.3, method='awism-ea', seed=1)
    assert tour.stop_reason == StopReason.TIME_LIMIT
    assert tour.search_stop_reason in (StopReason.TIME_LIMIT, None)
    cancelled = plan_tour(points, time_limit=30.0, method='awism-ea', seed=1,
                          should_stop=lambda: True)
    assert cancelled.stop_reason == StopReason.CANCELLED


def test_heartbeats_keep_coming_while_nothing_improves():
    """Ticks at most TICK_SECONDS apart carry the current best; history ends at the tour."""
    points = random_instance(80, 1.0, seed=16)
    events = []
    tour = plan_tour(points, time_limit=1.5, seed=2,
                     on_progress=lambda e: events.append((time.perf_counter(), e)))
    ticks = [e for _, e in events if e.tick]
    assert ticks
    gaps = np.diff([t for t, _ in events])
    # A hang guard with room for a shared machine: the promise is TICK_SECONDS.
    assert gaps.max() < 0.5 and TICK_SECONDS == 0.1
    best = math.inf
    for _, event in events:
        if event.tick:
            assert event.best_cost == best
        best = event.best_cost
    times, lengths = np.array(tour.history).T
    assert np.all(np.diff(times) >= 0) and np.all(np.diff(lengths) < 0)
    assert lengths[-1] == tour.cost
    assert set(lengths) <= {e.best_cost for _, e in events if not e.tick}


def run_with_an_unbounded_incumbent(problem, time_limit, pick_seed):
    """
    Return a Run whose incumbent is an ETSP tour without a bound, and its sequence.

    IRIS's headings are offered without its bound, as the local search offers its tours;
    the pick is a random order (far longer: its final tour must lose to the incumbent).
    """
    sequence = etsp_sequence(problem.points)
    headings = solve_dtp(problem.points, sequence, k_max=16).headings
    run = Run(problem, time_limit, None, time.perf_counter(), None, PlanParameters(),
              'awism-ea')
    assert run.offer(sequence, headings)
    assert math.isnan(run.result()[3])
    run.pick = np.random.default_rng(pick_seed).permutation(problem.n)
    return run, sequence


def test_an_incumbent_the_pick_did_not_beat_gets_a_bound_of_its_own():
    """
    The final IRIS bounds the incumbent's sequence too when the pick's tour loses to it.

    An ETSP tour offered without a bound, a far longer pick (a random order, whose final
    tour the incumbent must beat); the bound must hold for the incumbent's sequence: at
    most the best tour over 72 headings per target (a numpy DP) of that sequence.
    """
    points = random_instance(30, 1.0, 3)
    run, sequence = run_with_an_unbounded_incumbent(Problem(points), 5.0, 5)
    run.final()
    assert np.array_equal(run.sequence, sequence)
    assert math.isfinite(run.lower_bound)
    assert run.lower_bound <= dense_optimum(points, sequence, 1.0, 72) + 1e-9
    assert run.lower_bound <= run.cost


@pytest.mark.parametrize('vehicle', [False, True])
@pytest.mark.parametrize('weak', [False, True])
def test_paper_timing_takes_the_final_tour_to_the_gap_when_the_pick_loses(vehicle, weak):
    """
    The paper's timing (an unbounded final IRIS) ends every final tour within the gap.

    The incumbent an ETSP tour (a vehicle's: its best path), its bound none or IRIS's at
    4 headings a target; the pick a random order, whose tour loses; the budget spent.  The
    previous code left a tour's bound as it was (CI saw gap 10 % with a 2 % tolerance,
    under load), and a path's weak one.
    """
    points = random_instance(30, 1.0, 3)
    problem = Problem(points, end='open') if vehicle else Problem(points)
    run, sequence = run_with_an_unbounded_incumbent(problem, 0.01, 5)
    if weak:
        path_sequence, path_headings = run.result()[:2]
        _, solution = problem.solve_headings(path_sequence, path_headings, k_max=4,
                                             gap_tolerance=0.0)
        run.offer_result(path_sequence, path_headings, solution.lower_bound)
        _, _, cost, bound = run.result()
        assert (cost - bound) / cost > 2.0 * PlanParameters().final.gap_tolerance
    time.sleep(0.02)
    run.final(unbounded=True)
    path_sequence, _, cost, bound = run.result()
    if not vehicle:
        assert np.array_equal(path_sequence, sequence)
    assert (cost - bound) / cost <= PlanParameters().final.gap_tolerance + 1e-12
    assert bound <= dense_optimum(points, path_sequence, 1.0, 72, closed=not vehicle) + 1e-9


@pytest.mark.parametrize('vehicle', [False, True])
def test_an_unbounded_incumbent_is_bounded_when_the_pick_takes_all_the_time(vehicle):
    """
    The pick's IRIS cut at the deadline still leaves the incumbent's sequence a bound.

    As above, with a budget far shorter than the pick's IRIS needs (a random order of
    300 targets: on a quiet machine the previous code left the incumbent unbounded every
    time); for a vehicle's problem (an open path) the incumbent is its best path.
    """
    points = random_instance(300, 1.0, 4)
    problem = Problem(points, end='open') if vehicle else Problem(points)
    run, sequence = run_with_an_unbounded_incumbent(problem, 0.01, 6)
    run.final()
    path_sequence, _, cost, bound = run.result()
    assert np.array_equal(path_sequence, sequence) if not vehicle else \
        sorted(path_sequence) == list(range(300))
    assert math.isfinite(bound) and bound <= cost
    assert bound <= dense_optimum(points, path_sequence, 1.0, 72, closed=not vehicle) + 1e-9
