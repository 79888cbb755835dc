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


import time
import types

from hypothesis import given, settings, strategies as st
import numpy as np
import pytest
from support import euclidean_length

from wism_planner import ea as ea_module
from wism_planner.ea import (_breed, _cut_points, _select, _tournament, EAParameters, evolve,
                             order_crossover, random_population, seed_state, simple_inversion)


def invert(parent, i, j):
    child = np.empty_like(parent)
    simple_inversion(parent, i, j, child)
    return child


def crossover(first, second, i, j):
    child = np.empty_like(first)
    order_crossover(first, second, i, j, child, np.zeros(len(first), dtype=np.bool_))
    return child


def test_simple_inversion_reverses_the_segment():
    """SIM reverses positions i..j and keeps everything else."""
    parent = np.arange(8)
    np.testing.assert_array_equal(invert(parent, 2, 5), [0, 1, 5, 4, 3, 2, 6, 7])
    np.testing.assert_array_equal(invert(parent, 0, 7), parent[::-1])


def test_order_crossover_matches_its_definition():
    """OX1 (Larranaga et al. 1999) with one offspring, worked by hand."""
    first = np.array([1, 2, 3, 4, 5, 6, 7, 8]) - 1
    second = np.array([2, 4, 6, 8, 7, 5, 3, 1]) - 1
    # Positions 3..5 keep 4 5 6 of the first parent.  The second parent read from
    # position 6 on, cyclically, without 4 5 6, is 3 1 2 8 7; those fill positions
    # 6, 7, 0, 1, 2.
    child = crossover(first, second, 3, 5) + 1
    np.testing.assert_array_equal(child, [2, 8, 7, 4, 5, 6, 3, 1])


@settings(max_examples=200, deadline=None)
@given(st.integers(2, 40), st.data())
def test_operators_keep_permutations(n, data):
    """Both operators always return permutations of the same locations."""
    rng = np.random.default_rng(data.draw(st.integers(0, 2**32 - 1)))
    first, second = rng.permutation(n), rng.permutation(n)
    i = data.draw(st.integers(0, n - 1))
    j = data.draw(st.integers(i, n - 1))
    for child in (invert(first, i, j), crossover(first, second, i, j)):
        np.testing.assert_array_equal(np.sort(child), np.arange(n))
    np.testing.assert_array_equal(crossover(first, second, i, j)[i:j + 1], first[i:j + 1])


def tour_length(points):
    """Return the EA's fitness: the Euclidean tour length (the tests' oracle)."""
    return lambda sequence: euclidean_length(points, sequence)


def test_parameters_are_validated():
    """Population, tournament, elite and probability ranges are cross-checked."""
    EAParameters()
    for bad in ({'population_size': 1}, {'elite_size': 100}, {'elite_size': -1},
                {'tournament_size': 0}, {'tournament_size': 101},
                {'mutation_probability': 1.5}, {'population_size': 10.0}):
        with pytest.raises(ValueError):
            EAParameters(**bad)


def test_elitism_keeps_the_best_and_the_run_is_reproducible():
    """The elite carry the best forward; the same seed and budget give the same result."""
    points = np.random.default_rng(0).uniform(size=(30, 2))
    evaluate = tour_length(points)
    parameters = EAParameters(population_size=30, elite_size=5)
    runs = []
    for _ in range(2):
        population = random_population(30, 30, np.random.default_rng(1))
        runs.append(evolve(population, parameters, evaluate=evaluate, seed=3,
                           max_generations=60))
    assert runs[0].estimate == pytest.approx(evaluate(runs[0].sequence))
    assert runs[0].estimate < min(evaluate(row) for row in
                                  random_population(30, 30, np.random.default_rng(1)))
    np.testing.assert_array_equal(runs[0].sequence, runs[1].sequence)
    assert runs[0].generations == 60 and runs[0].evaluations == 30 * 61
    # The next population starts with the elite copies of the best.
    assert all(np.array_equal(row, runs[0].sequence) for row in runs[0].final_population[:5])


def test_cancellation_stops_a_slow_evaluator_promptly():
    """should_stop is honoured between evaluations, not only between generations."""
    points = np.random.default_rng(0).uniform(size=(20, 2))
    base = tour_length(points)

    def slow(sequence):
        time.sleep(0.01)
        return base(sequence)

    stop_at = time.perf_counter() + 0.2
    t0 = time.perf_counter()
    result = evolve(random_population(20, 20, np.random.default_rng(0)),
                    EAParameters(population_size=20, elite_size=2), evaluate=slow, seed=0,
                    should_stop=lambda: time.perf_counter() > stop_at)
    assert result.stop_reason == 'cancelled'
    # Uncancelled it runs on (no time limit); a generous margin for a loaded machine (CI
    # runs two suites side by side: 0.69 s seen).
    assert time.perf_counter() - t0 < 2.0
    assert np.isfinite(result.estimate)


def test_tournaments_pick_ranks_with_the_order_statistic_odds():
    """With replacement, size s: P(rank r wins) = ((P - r) / P)^s - ((P - r - 1) / P)^s."""
    size, population = 3, 10
    fitness = np.random.default_rng(0).permutation(population).astype(np.float64)
    state = seed_state(5)
    draws = 200000
    wins = np.bincount([int(fitness[_tournament(fitness, size, state)]) for _ in range(draws)],
                       minlength=population) / draws
    r = np.arange(population)
    expected = ((population - r) / population) ** size - \
        ((population - r - 1) / population) ** size
    # Standard errors are at most 0.0011.
    np.testing.assert_allclose(wins, expected, atol=0.005)


def test_cut_points_are_uniform_over_pairs():
    """Every pair i < j of n positions is drawn with probability 1 / C(n, 2)."""
    n = 6
    state = seed_state(6)
    counts = {}
    for _ in range(150000):
        i, j = _cut_points(state, n)
        assert 0 <= i < j < n
        counts[(i, j)] = counts.get((i, j), 0) + 1
    assert len(counts) == 15
    np.testing.assert_allclose(np.array(list(counts.values())) / 150000, 1 / 15, atol=0.004)


@pytest.mark.parametrize('mutation_probability', [0.0, 0.3, 0.8, 1.0])
def test_mutation_probability_splits_inversion_and_crossover(mutation_probability):
    """Identical parents: crossover copies the parent, an inversion (i < j) never does."""
    n = 12
    parent = np.random.default_rng(1).permutation(n)
    population = np.tile(parent, (8, 1))
    offspring = np.empty((20000, n), dtype=np.int64)
    origins = np.empty((20000, 3), dtype=np.int64)
    _breed(population, np.zeros(8), offspring, 3, mutation_probability, seed_state(7),
           np.zeros(n, dtype=np.bool_), origins)
    inverted = np.mean(np.any(offspring != parent, axis=1))
    # Standard error at most 0.0036.
    assert inverted == pytest.approx(mutation_probability, abs=0.015)
    # Each mutant's origin names its parent and the reversed stretch.
    for child, (a, i, j) in zip(offspring, origins):
        assert 0 <= i < j < n
        if a >= 0:
            expected = population[a].copy()
            expected[i:j + 1] = expected[i:j + 1][::-1]
            assert np.array_equal(child, expected)


def test_selection_keeps_the_elite_and_truncates_the_offspring():
    """Elite copies of the best ever, then the best offspring in order of fitness."""
    rng = np.random.default_rng(2)
    n, size, elite = 7, 10, 3
    population = np.stack([rng.permutation(n) for _ in range(size)])
    fitness = rng.uniform(5, 6, size)
    offspring = np.stack([rng.permutation(n) for _ in range(16)])
    offspring_fitness = rng.uniform(4, 7, 16)
    best = population[np.argmin(fitness)].copy()
    best_value = np.array([fitness.min()])
    before = best_value[0]
    improved = _select(population, fitness, offspring, offspring_fitness, elite, best,
                       best_value)
    assert improved == (offspring_fitness.min() < before)
    assert best_value[0] == min(offspring_fitness.min(), before)
    if improved:
        np.testing.assert_array_equal(best, offspring[np.argmin(offspring_fitness)])
    np.testing.assert_array_equal(population[:elite], np.tile(best, (elite, 1)))
    np.testing.assert_array_equal(fitness[elite:], np.sort(offspring_fitness)[:size - elite])


@pytest.mark.parametrize('min_batch', [1, 3])
def test_batched_evaluation_runs_the_same_search(min_batch):
    """evaluate_many with any batch size gives the run that one-at-a-time evaluate gives."""
    points = np.random.default_rng(4).uniform(size=(25, 2))
    evaluate = tour_length(points)
    parameters = EAParameters(population_size=24, elite_size=3)
    batches = []

    def evaluate_many(rows):
        batches.append(len(rows))
        return np.array([evaluate(row) for row in rows])

    runs = [evolve(random_population(25, 24, np.random.default_rng(1)), parameters, seed=7,
                   max_generations=30, **fitness)
            for fitness in ({'evaluate': evaluate},
                            {'evaluate_many': evaluate_many, 'min_batch': min_batch})]
    np.testing.assert_array_equal(runs[0].sequence, runs[1].sequence)
    assert runs[0].estimate == runs[1].estimate
    assert runs[1].evaluations == 24 * 31
    assert min(batches) >= min_batch
    with pytest.raises(ValueError, match='exactly one'):
        evolve(random_population(25, 24, 0), parameters, evaluate=evaluate,
               evaluate_many=evaluate_many, max_generations=1)
    with pytest.raises(ValueError, match='min_batch'):
        evolve(random_population(25, 24, 0), parameters, evaluate_many=evaluate_many,
               max_generations=1, min_batch=0)


def test_no_batch_is_smaller_than_min_batch_when_enough_rows_are_left(monkeypatch):
    """
    A clock where a row takes 1 ms: batches of 4-5 rows (5 ms of work, at least 4).

    24 rows in batches of 4 or 5 can leave fewer than 4 for last: they join the batch
    before (evaluate_many's threads each get a row).
    """
    clock = [0.0]
    monkeypatch.setattr(ea_module, 'time', types.SimpleNamespace(perf_counter=lambda: clock[0]))
    points = np.random.default_rng(4).uniform(size=(25, 2))
    evaluate = tour_length(points)
    batches = []

    def evaluate_many(rows):
        batches.append(len(rows))
        clock[0] += 1e-3 * len(rows)
        return np.array([evaluate(row) for row in rows])

    evolve(random_population(25, 24, np.random.default_rng(1)),
           EAParameters(population_size=24, elite_size=3), seed=7, max_generations=3,
           evaluate_many=evaluate_many, min_batch=4)
    assert min(batches) >= 4, batches
    assert sum(batches) == 24 * 4


def test_cancellation_stops_a_slow_batch_evaluator_promptly():
    """Batches of a slow evaluator stay near 5 ms of work: a cancel is seen within one."""
    points = np.random.default_rng(0).uniform(size=(20, 2))
    base = tour_length(points)

    def slow_many(rows):
        time.sleep(0.01 * len(rows))
        return np.array([base(row) for row in rows])

    stop_at = time.perf_counter() + 0.2
    t0 = time.perf_counter()
    result = evolve(random_population(20, 20, np.random.default_rng(0)),
                    EAParameters(population_size=20, elite_size=2), evaluate_many=slow_many,
                    seed=0, should_stop=lambda: time.perf_counter() > stop_at)
    assert result.stop_reason == 'cancelled'
    # Uncancelled it runs on (no time limit); a generous margin for a loaded machine (CI
    # runs two suites side by side: 0.69 s seen).
    assert time.perf_counter() - t0 < 2.0
    assert np.isfinite(result.estimate)
