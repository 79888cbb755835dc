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
The evolutionary algorithm over visiting sequences (Algorithm 1 of the paper).

A generational EA on permutations: every offspring comes from a tournament-selected
parent by Simple Inversion Mutation (probability p_m) or, otherwise, by OX1 crossover
with a second tournament-selected parent; after evaluating the offspring, the next
population is e copies of the best sequence so far followed by the N - e best
offspring (lines 11-15).  Fitness is a tour-cost estimate to minimise.  Random
numbers come from a SplitMix64 stream of the EA's own, so runs are reproducible and
independent of other threads.  With the WiSM surrogate the whole generation loop
runs in numba without the GIL.
"""

from dataclasses import dataclass
import time

import numba as nb
import numpy as np

from .budget import StopReason
from .surrogate import inversion_estimate, sequence_estimate
from .validation import check_integer, check_options, Interval, option

_GOLDEN = np.uint64(0x9E3779B97F4A7C15)
_MIX1 = np.uint64(0xBF58476D1CE4E5B9)
_MIX2 = np.uint64(0x94D049BB133111EB)
_S30 = np.uint64(30)
_S27 = np.uint64(27)
_S31 = np.uint64(31)
_S11 = np.uint64(11)
_UNIT = 1.0 / 9007199254740992.0  # 2^-53
# Generations per kernel call are sized so one call takes about this long (s): the
# caller sees the clock, cancellation and progress this often.
_CHUNK_SECONDS = 0.005


@dataclass(frozen=True)
class EAParameters:
    """The EA's settings (Algorithm 1; defaults: the paper's)."""

    population_size: int = option(100, 'EA population size N', Interval(int, 2, 100000))
    tournament_size: int = option(3, 'EA tournament size t (<= population_size)',
                                  Interval(int, 1, 100000))
    mutation_probability: float = option(
        0.8, 'EA probability of mutation instead of crossover p_m', Interval(float, 0.0, 1.0))
    elite_size: int = option(20, 'EA elite size e (< population_size)',
                             Interval(int, 0, 99999))

    def __post_init__(self):
        check_options(self)
        if self.tournament_size > self.population_size:
            raise ValueError(f'tournament_size must be in [1, population_size = '
                             f'{self.population_size}]; got {self.tournament_size}')
        if self.elite_size >= self.population_size:
            raise ValueError(f'elite_size must be in [0, population_size = '
                             f'{self.population_size}); got {self.elite_size}')


@nb.njit(cache=True, nogil=True)
def _next_u64(state):
    """SplitMix64: advance ``state[0]`` and return 64 random bits."""
    state[0] += _GOLDEN
    z = state[0]
    z = (z ^ (z >> _S30)) * _MIX1
    z = (z ^ (z >> _S27)) * _MIX2
    return z ^ (z >> _S31)


@nb.njit(cache=True, nogil=True)
def _uniform(state):
    return np.float64(_next_u64(state) >> _S11) * _UNIT


@nb.njit(cache=True, nogil=True)
def _below(state, k):
    """Return a uniform integer in [0, k)."""
    return min(np.int64(_uniform(state) * k), k - 1)


@nb.njit(cache=True, nogil=True)
def _cut_points(state, n):
    """Two distinct positions i < j."""
    i = _below(state, n)
    j = _below(state, n - 1)
    if j >= i:
        j += 1
    else:
        i, j = j, i
    return i, j


@nb.njit(cache=True, nogil=True)
def simple_inversion(parent, i, j, child):
    """Write ``parent`` with positions i..j reversed to ``child`` (SIM)."""
    n = parent.shape[0]
    for k in range(n):
        child[k] = parent[k]
    while i < j:
        child[i] = parent[j]
        child[j] = parent[i]
        i += 1
        j -= 1


@nb.njit(cache=True, nogil=True)
def order_crossover(first, second, i, j, child, used):
    """
    Write the OX1 offspring of ``first`` and ``second`` to ``child``.

    Positions i..j come from ``first``; the other positions,
    from j + 1 on (cyclically), take the locations of ``second`` in its order from
    j + 1 on, skipping those already placed.  ``used`` is scratch of length n.
    """
    n = first.shape[0]
    for k in range(n):
        used[k] = False
    for k in range(i, j + 1):
        child[k] = first[k]
        used[first[k]] = True
    at = (j + 1) % n
    for step in range(n):
        city = second[(j + 1 + step) % n]
        if not used[city]:
            child[at] = city
            used[city] = True
            at = (at + 1) % n


@nb.njit(cache=True, nogil=True)
def _tournament(fitness, size, state):
    best = _below(state, fitness.shape[0])
    for _ in range(size - 1):
        other = _below(state, fitness.shape[0])
        if fitness[other] < fitness[best]:
            best = other
    return best


@nb.njit(cache=True, nogil=True)
def _breed(population, fitness, offspring, tournament_size, mutation_probability, state,
           used, origins):
    """
    Fill ``offspring`` with one child per row (lines 4-10 of Algorithm 1).

    ``origins[c]`` gets (parent, i, j) of a mutant, (-1, i, j) of a crossover child.
    """
    n = population.shape[1]
    for c in range(offspring.shape[0]):
        a = _tournament(fitness, tournament_size, state)
        if _uniform(state) < mutation_probability:
            i, j = _cut_points(state, n)
            simple_inversion(population[a], i, j, offspring[c])
            origins[c, 0] = a
        else:
            b = _tournament(fitness, tournament_size, state)
            i, j = _cut_points(state, n)
            order_crossover(population[a], population[b], i, j, offspring[c], used)
            origins[c, 0] = -1
        origins[c, 1] = i
        origins[c, 2] = j


@nb.njit(cache=True, nogil=True)
def _select(population, fitness, offspring, offspring_fitness, elite_size, best, best_value):
    """
    Next population: ``elite_size`` copies of the best of both, then the best offspring.

    ``best`` / ``best_value[0]`` hold the best sequence so far and are updated.
    Returns True when the best improved.
    """
    improved = False
    n = best.shape[0]
    # Rows are copied element by element: a row assignment compiles numba's broadcasting
    # (cold start).
    for c in range(offspring.shape[0]):
        if offspring_fitness[c] < best_value[0]:
            best_value[0] = offspring_fitness[c]
            for i in range(n):
                best[i] = offspring[c, i]
            improved = True
    order = np.argsort(offspring_fitness, kind='mergesort')
    size = population.shape[0]
    for k in range(elite_size):
        for i in range(n):
            population[k, i] = best[i]
        fitness[k] = best_value[0]
    for k in range(size - elite_size):
        for i in range(n):
            population[elite_size + k, i] = offspring[order[k], i]
        fitness[elite_size + k] = offspring_fitness[order[k]]
    return improved


@nb.njit(cache=True, nogil=True)
def _surrogate_generations(population, fitness, offspring, offspring_fitness, settings,
                           mutation_probability, state, used, origins, best, best_value,
                           generations, pts, model, cache, work):
    """Run ``generations`` generations with WiSM fitness; return the number of improvements."""
    tournament_size, elite_size = settings[0], settings[1]
    improvements = 0
    for _ in range(generations):
        _breed(population, fitness, offspring, tournament_size, mutation_probability, state,
               used, origins)
        for c in range(offspring.shape[0]):
            a = origins[c, 0]
            if a >= 0:
                # A mutant differs from its parent in the windows across the two cuts.
                offspring_fitness[c] = inversion_estimate(
                    pts, population[a], fitness[a], origins[c, 1], origins[c, 2],
                    offspring[c], model, cache, work)
            else:
                offspring_fitness[c] = sequence_estimate(pts, offspring[c], model, cache,
                                                         work)
        if _select(population, fitness, offspring, offspring_fitness, elite_size, best,
                   best_value):
            improvements += 1
    return improvements


@dataclass(frozen=True)
class Progress:
    """An improvement of the best estimate during a run, with the best sequence."""

    elapsed: float
    generation: int
    evaluations: int
    best_estimate: float
    sequence: np.ndarray


@dataclass(frozen=True)
class EAResult:
    """The best sequence found and the run's counters."""

    sequence: np.ndarray
    estimate: float
    generations: int
    evaluations: int
    elapsed: float
    stop_reason: StopReason
    final_population: np.ndarray
    final_fitness: np.ndarray


def check_seed(seed):
    """
    Return ``seed`` if it is None, an integer >= 0 or a SeedSequence.

    :raises ValueError: naming ``seed`` otherwise (numpy's own errors do not).
    """
    if seed is None or isinstance(seed, np.random.SeedSequence):
        return seed
    if isinstance(seed, (bool, np.bool_)) or not isinstance(seed, (int, np.integer)) \
            or seed < 0:
        raise ValueError(f'seed must be None or an integer >= 0; got {seed!r}')
    return int(seed)


def seed_state(seed) -> np.ndarray:
    """Return the EA's random state from an int, a SeedSequence or None (fresh entropy)."""
    seed = check_seed(seed)
    sequence = seed if isinstance(seed, np.random.SeedSequence) else \
        np.random.SeedSequence(seed)
    return sequence.generate_state(1, dtype=np.uint64)


def evolve(initial_population, parameters: EAParameters, *, surrogate=None,
           evaluate=None, evaluate_many=None, seed=None, deadline: float | None = None,
           max_generations: int | None = None, max_evaluations: int | None = None,
           should_stop=None, on_progress=None, scale: float = 1.0,
           inject=None, min_batch: int = 1) -> EAResult:
    """
    Run Algorithm 1 from ``initial_population`` until a stop condition.

    Fitness comes from ``surrogate`` (a :class:`~wism_planner.surrogate.TourEstimator`,
    the fast path: whole generations in numba), from ``evaluate`` (a function from
    one sequence to its cost; the stop conditions are checked between calls) or from
    ``evaluate_many`` (a function from an (m, n) array of sequences to their m costs,
    called on batches of about 5 ms of work, between which the stop conditions are
    checked: an evaluator that shares a batch among threads).

    :param deadline: ``time.perf_counter()`` value at which to stop, or None.
    :param max_generations: stop after this many generations, or None.
    :param max_evaluations: stop once this many offspring were evaluated, or None.
    :param should_stop: polled between chunks of about 5 ms of work; True stops.
    :param on_progress: called with a :class:`Progress` on every improvement.
    :param scale: multiplies the surrogate's unit-radius estimates (the turning radius).
    :param inject: polled between chunks; a sequence it returns replaces the worst
        individual (a tour found meanwhile by another solver).
    :param min_batch: the fewest rows per ``evaluate_many`` call, even when a row takes
        longer than a chunk (the evaluator's thread count).
    :raises ValueError: if no stop condition is given or the inputs are inconsistent.
    """
    t0 = time.perf_counter()

    def interrupted():
        return (should_stop is not None and should_stop()) or \
            (deadline is not None and time.perf_counter() >= deadline)

    if sum(f is not None for f in (surrogate, evaluate, evaluate_many)) != 1:
        raise ValueError('give exactly one of surrogate, evaluate and evaluate_many')
    if deadline is None and max_generations is None and max_evaluations is None \
            and should_stop is None:
        raise ValueError('evolve needs a deadline, a generation or evaluation cap, or '
                         'should_stop')
    population = np.array(initial_population, dtype=np.int64)
    size, n = population.shape
    if size != parameters.population_size:
        raise ValueError(f'the initial population has {size} rows; population_size is '
                         f'{parameters.population_size}')
    state = seed_state(seed)
    settings = np.array([parameters.tournament_size, parameters.elite_size], dtype=np.int64)
    p_m = float(parameters.mutation_probability)
    offspring = np.empty_like(population)
    offspring_fitness = np.empty(size)
    used = np.zeros(n, dtype=np.bool_)
    origins = np.zeros((size, 3), dtype=np.int64)
    if surrogate is not None:
        pts, model, cache, work = surrogate.kernel_arguments()

        def evaluate(sequence):
            return sequence_estimate(pts, sequence, model, cache, work)

    batch_rows = check_integer(min_batch, 'min_batch')

    def evaluate_rows(rows, out, first_free):
        # Fill out[:k] with the fitness of rows[:k] and return k, the rows done before
        # a stop condition (the first one regardless if first_free).
        nonlocal batch_rows
        done = 0
        while done < len(rows):
            if (done > 0 or not first_free) and interrupted():
                break
            if evaluate_many is None:
                out[done] = evaluate(rows[done])
                done += 1
                continue
            stop = min(len(rows), done + batch_rows)
            if len(rows) - stop < min_batch:
                # The rows left would make a batch below min_batch: they join this one.
                stop = len(rows)
            t_batch = time.perf_counter()
            out[done:stop] = evaluate_many(rows[done:stop])
            per_row = max((time.perf_counter() - t_batch) / (stop - done), 1e-7)
            batch_rows = max(min_batch, min(2 * batch_rows, int(_CHUNK_SECONDS / per_row)))
            done = stop
        return done

    # The first individual is always evaluated; a large population of long tours can
    # take longer than the budget, so the rest stop at the deadline (unevaluated = inf).
    fitness = np.full(size, np.inf)
    evaluations = evaluate_rows(population, fitness, True)
    first = int(np.argmin(fitness))
    best = population[first].copy()
    best_value = np.array([fitness[first]])
    generations = 0
    chunk = 1
    stop_reason = StopReason.GENERATIONS

    def report():
        if on_progress is not None:
            on_progress(Progress(time.perf_counter() - t0, generations, evaluations,
                                 float(best_value[0]) * scale, best.copy()))

    report()
    while True:
        if should_stop is not None and should_stop():
            stop_reason = StopReason.CANCELLED
            break
        if deadline is not None and time.perf_counter() >= deadline:
            stop_reason = StopReason.TIME_LIMIT
            break
        if max_generations is not None and generations >= max_generations:
            stop_reason = StopReason.GENERATIONS
            break
        if max_evaluations is not None and evaluations >= max_evaluations:
            stop_reason = StopReason.EVALUATIONS
            break
        if inject is not None:
            extra = inject()
            if extra is not None:
                worst = int(np.argmax(fitness))
                population[worst] = extra
                evaluations += evaluate_rows(population[worst:worst + 1],
                                             fitness[worst:worst + 1], True)
                if fitness[worst] < best_value[0]:
                    best_value[0] = fitness[worst]
                    best[:] = population[worst]
                    report()
        todo = chunk
        if max_generations is not None:
            todo = min(todo, max_generations - generations)
        if max_evaluations is not None:
            todo = min(todo, -(-(max_evaluations - evaluations) // size))
        t_chunk = time.perf_counter()
        if surrogate is not None:
            improvements = _surrogate_generations(
                population, fitness, offspring, offspring_fitness, settings, p_m, state,
                used, origins, best, best_value, todo, pts, model, cache, work)
        else:
            # Slow evaluators are checked between individuals; an interrupted
            # generation is dropped.
            _breed(population, fitness, offspring, parameters.tournament_size, p_m, state,
                   used, origins)
            c = evaluate_rows(offspring, offspring_fitness, False)
            if c < size:
                evaluations += c
                continue
            improvements = int(_select(population, fitness, offspring, offspring_fitness,
                                       parameters.elite_size, best, best_value))
        generations += todo
        evaluations += todo * size
        if improvements:
            report()
        spent = time.perf_counter() - t_chunk
        if surrogate is not None:
            # Size the next call to about _CHUNK_SECONDS, growing at most 2x per call.
            per_generation = max(spent / todo, 1e-7)
            chunk = max(1, min(2 * todo, int(_CHUNK_SECONDS / per_generation)))
    return EAResult(sequence=best.copy(), estimate=float(best_value[0]) * scale,
                    generations=generations, evaluations=evaluations,
                    elapsed=time.perf_counter() - t0, stop_reason=stop_reason,
                    final_population=population.copy(), final_fitness=fitness * scale)


def random_population(n: int, size: int, seed) -> np.ndarray:
    """``size`` uniformly random permutations of range(n)."""
    rng = np.random.default_rng(seed)
    return np.stack([rng.permutation(n) for _ in range(size)]) if n else \
        np.zeros((size, 0), dtype=np.int64)
