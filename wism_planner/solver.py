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
The planner front end: ``plan_tour`` and its result, ``Tour``.

Methods (``method=``):

- ``'wism-ea'``: the paper's WiSM-EA: the EA over sequences from random permutations
  with the windowing surrogate as fitness, then IRIS headings for the best sequence;
- ``'iwism-ea'``: the same, the initial population being the Euclidean TSP tour;
- ``'mwism-ea'``: beyond the paper: the Euclidean TSP tour and N - 1 random
  permutations as the initial population;
- ``'wiris-ea'`` / ``'iris-ea'``: the EA with open-IRIS window costs (k_max 16,
  cached) or closed IRIS per sequence (k_max 16) as fitness;
- ``'baseline'``: the Euclidean TSP sequence with IRIS headings (defines C_r);
- ``'aa'``: the Alternating Algorithm on the Euclidean TSP sequence;
- ``'sa'``: the sampling-based GTSP transformation with ``samples`` headings each.

``time_limit`` is the whole budget: the EA stops early enough for the final IRIS
to finish within it.
"""

from dataclasses import dataclass, field
import math
import time

import numpy as np

from .baselines import alternating_headings, sampled_tour, tour_length
from .dtp import check_points, solve_dtp, tour_poses
from .dubins import check_turning_radius
from .ea import EAParameters, evolve, random_population
from .etsp import etsp_sequence
from .surrogate import load_model, SurrogateModel, TourEstimator
from .windows import WindowedIris

METHODS = ('wism-ea', 'iwism-ea', 'mwism-ea', 'wiris-ea', 'iris-ea', 'baseline', 'aa', 'sa')
EA_METHODS = ('wism-ea', 'iwism-ea', 'mwism-ea', 'wiris-ea', 'iris-ea')
SURROGATE_METHODS = ('wism-ea', 'iwism-ea', 'mwism-ea')
_EA_OPTIONS = {'population_size', 'tournament_size', 'mutation_probability', 'elite_size',
               'k_max', 'final_gap_tolerance', 'max_generations', 'max_evaluations',
               'paper_timing', 'model', 'cache_size', 'fitness_k_max'}
_OPTIONS = {
    'wism-ea': _EA_OPTIONS, 'iwism-ea': _EA_OPTIONS, 'mwism-ea': _EA_OPTIONS,
    'wiris-ea': _EA_OPTIONS,
    'iris-ea': _EA_OPTIONS, 'baseline': {'k_max', 'final_gap_tolerance'}, 'aa': set(),
    'sa': {'samples'},
}
# Seconds of final IRIS reserved per target when the budget is shared with the EA; the
# reserve is capped at a quarter of the budget (IRIS is anytime).
_IRIS_SECONDS_PER_TARGET = 0.006
_IRIS_SHARE = 0.25


@dataclass(frozen=True)
class Tour:
    """
    A planned closed Dubins tour through all targets.

    ``sequence`` lists input indices, starting at 0; ``headings[i]`` (rad, [0, 2pi))
    is the heading at ``points[sequence[i]]``.  ``cost`` is the tour's length in
    metres and ``lower_bound`` a proven lower bound on the best tour for this
    sequence (NaN where the method gives none); ``estimate`` is the best surrogate
    (or fitness) value of the EA, NaN for the other methods.  Duplicated targets are
    visited together; ``merged`` lists (duplicate, kept) index pairs.
    """

    points: np.ndarray
    sequence: np.ndarray
    headings: np.ndarray
    cost: float
    lower_bound: float
    gap: float
    estimate: float
    evaluations: int
    generations: int
    elapsed: float
    method: str
    turning_radius: float
    time_limit: float
    stop_reason: str
    parameters: dict = field(default_factory=dict)
    merged: tuple = ()

    def sample(self, step: float) -> np.ndarray:
        """
        Poses (x, y, yaw) every ``step`` metres along the closed tour.

        The first and last rows are the first target; every target is a row, exactly.
        """
        step = float(step)
        if not (step > 0.0 and math.isfinite(step)):
            raise ValueError(f'step must be a positive number of metres; got {step!r}')
        return tour_poses(self.points, self.sequence, self.headings, self.turning_radius, step)

    def summary(self) -> str:
        """One line: method, cost, lower bound, gap, counters and time."""
        bound = 'no bound' if math.isnan(self.lower_bound) else \
            f'lower bound {self.lower_bound:.4f} m, gap {100 * self.gap:.2f} %'
        return (f'{self.method}: {len(self.sequence)} targets, cost {self.cost:.4f} m, {bound}, '
                f'{self.generations} generations, {self.evaluations} evaluations, '
                f'{self.elapsed:.2f} s')

    def to_dict(self, step: float | None = None) -> dict:
        """Return a JSON-ready record; ``step`` adds the sampled path (NaN becomes None)."""

        def number(value):
            return None if math.isnan(value) else value

        record = {
            'sequence': self.sequence.tolist(), 'headings': self.headings.tolist(),
            'cost': self.cost, 'lower_bound': number(self.lower_bound),
            'gap': number(self.gap), 'estimate': number(self.estimate),
            'elapsed': self.elapsed, 'method': self.method,
            'turning_radius': self.turning_radius, 'time_limit': self.time_limit,
            'generations': self.generations, 'evaluations': self.evaluations,
            'stop_reason': self.stop_reason,
            'parameters': {k: v for k, v in self.parameters.items()
                           if isinstance(v, (int, float, str, bool, type(None)))},
            'merged': [list(pair) for pair in self.merged],
        }
        if step is not None:
            record['path'] = self.sample(step).tolist()
        return record


def _check_time_limit(time_limit):
    if isinstance(time_limit, bool):
        raise ValueError(f'time_limit must be a positive number of seconds; got {time_limit!r}')
    try:
        t = float(time_limit)
    except (TypeError, ValueError):
        raise ValueError(f'time_limit must be a positive number of seconds; got '
                         f'{time_limit!r}') from None
    if not (t > 0.0 and math.isfinite(t)):
        raise ValueError(f'time_limit must be a positive number of seconds; got {time_limit!r}')
    return t


def _positive_int(options, name, default):
    value = options.get(name, default)
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
        raise ValueError(f'{name} must be a positive integer; got {value!r}')
    return int(value)


def _nonnegative(options, name, default):
    value = options.get(name, default)
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not \
            (math.isfinite(value) and value >= 0):
        raise ValueError(f'{name} must be a finite number >= 0; got {value!r}')
    return float(value)


def _merge_duplicates(points):
    """Return unique points (first occurrences, input order) and (duplicate, kept) pairs."""
    _, first, inverse = np.unique(points, axis=0, return_index=True, return_inverse=True)
    kept_of = first[np.ravel(inverse)]
    merged = tuple((int(i), int(kept_of[i])) for i in range(len(points)) if kept_of[i] != i)
    return np.sort(first), merged


def _expand(sequence, headings, keep, merged):
    """Map a tour over unique points back to input indices, duplicates after their twin."""
    followers = {}
    for duplicate, kept in merged:
        followers.setdefault(kept, []).append(duplicate)
    full_sequence = []
    full_headings = []
    for index, heading in zip(sequence, headings):
        original = int(keep[index])
        for member in (original, *followers.get(original, ())):
            full_sequence.append(member)
            full_headings.append(heading)
    start = full_sequence.index(0)
    return (np.roll(np.array(full_sequence, dtype=np.int64), -start),
            np.roll(np.array(full_headings, dtype=np.float64), -start))


def plan_tour(points, *, time_limit: float, turning_radius: float = 1.0,
              method: str = 'wism-ea', seed=None, on_progress=None, should_stop=None,
              **method_options) -> Tour:
    """
    Plan a short closed Dubins tour through ``points``.

    :param points: (n, 2) target positions in metres, n >= 1.
    :param time_limit: total wall-clock budget in seconds, final IRIS included.
    :param turning_radius: minimum turning radius in metres.
    :param method: one of :data:`METHODS`.
    :param seed: int for reproducible runs, None for fresh randomness.
    :param on_progress: called with an :class:`~wism_planner.ea.Progress` whenever
        the EA's best estimate improves (EA methods only).
    :param should_stop: polled every few milliseconds; returning True ends the EA
        early and the best sequence so far gets its headings.
    :param method_options: EA settings (``population_size``, ``tournament_size``,
        ``mutation_probability``, ``elite_size``, ``max_generations``,
        ``max_evaluations``, ``model``, ``cache_size``, ``fitness_k_max``,
        ``paper_timing``), the final IRIS (``k_max``, ``final_gap_tolerance``) and
        ``samples`` for ``'sa'``.
    :raises ValueError: on empty or non-finite points (naming the index), unknown
        methods or options and invalid values.
    """
    t0 = time.perf_counter()
    pts = check_points(points)
    r = check_turning_radius(turning_radius)
    limit = _check_time_limit(time_limit)
    if method not in METHODS:
        raise ValueError(f'method must be one of {METHODS}; got {method!r}')
    unknown = set(method_options) - _OPTIONS[method]
    if unknown:
        raise ValueError(f'unknown option(s) for {method!r}: {", ".join(sorted(unknown))}; '
                         f'valid: {", ".join(sorted(_OPTIONS[method])) or "none"}')
    k_max = _positive_int(method_options, 'k_max', 1024)
    final_gap = _nonnegative(method_options, 'final_gap_tolerance', 1e-3)
    keep, merged = _merge_duplicates(pts)
    unique = pts[keep]
    n = len(unique)
    deadline = t0 + limit
    parameters = {'k_max': k_max, 'final_gap_tolerance': final_gap}
    estimate = math.nan
    generations = evaluations = 0
    stop_reason = 'exact'
    lower = gap = math.nan
    if n <= 3 or method == 'baseline':
        # Up to 3 targets there is one closed sequence (up to reversal, which keeps costs).
        sequence = np.arange(n) if n <= 3 else etsp_sequence(unique)
        solution = solve_dtp(unique, sequence, turning_radius=r, k_max=k_max,
                             gap_tolerance=final_gap,
                             time_limit=max(deadline - time.perf_counter(), 1e-3))
        headings, cost = solution.headings, solution.cost
        lower, gap = solution.lower_bound, solution.gap
        stop_reason = 'exact' if n <= 3 else solution.stop_reason
    elif method == 'aa':
        sequence = etsp_sequence(unique)
        headings = alternating_headings(unique, sequence)
        cost = tour_length(unique, sequence, headings, r)
        stop_reason = 'done'
    elif method == 'sa':
        samples = _positive_int(method_options, 'samples', 8)
        parameters = {'samples': samples}
        sequence, headings, cost = sampled_tour(unique, samples, r)
        stop_reason = 'done'
    else:
        result, parameters = _run_ea(unique, r, method, seed, deadline, limit, on_progress,
                                     should_stop, method_options, parameters)
        sequence = result.sequence
        estimate, generations, evaluations = result.estimate, result.generations, \
            result.evaluations
        iris_limit = None if parameters['paper_timing'] else \
            max(deadline - time.perf_counter(), 1e-3)
        if result.stop_reason == 'cancelled':
            # A cancelled caller wants control back now: one IRIS iteration.
            iris_limit = 1e-3
        solution = solve_dtp(unique, sequence, turning_radius=r, k_max=k_max,
                             gap_tolerance=final_gap, time_limit=iris_limit)
        headings, cost = solution.headings, solution.cost
        lower, gap = solution.lower_bound, solution.gap
        stop_reason = result.stop_reason
    full_sequence, full_headings = _expand(sequence, headings, keep, merged)
    for array in (full_sequence, full_headings):
        array.flags.writeable = False
    frozen_points = pts.copy()
    frozen_points.flags.writeable = False
    return Tour(points=frozen_points, sequence=full_sequence, headings=full_headings,
                cost=float(cost), lower_bound=float(lower), gap=float(gap),
                estimate=float(estimate), evaluations=int(evaluations),
                generations=int(generations), elapsed=time.perf_counter() - t0, method=method,
                turning_radius=r, time_limit=limit, stop_reason=stop_reason,
                parameters=parameters, merged=merged)


def warm_up(method: str = 'wism-ea', model=None) -> float:
    """
    Compile or load the kernels ``method`` uses, on a tiny instance; returns seconds.

    The first call of a numba kernel in a process compiles it (or loads it from the
    cache); doing that before the clock of a real plan starts keeps it out of the
    budget.
    """
    t0 = time.perf_counter()
    points = np.random.default_rng(0).uniform(-3.0, 3.0, (8, 2))
    options = {'max_generations': 1} if method in EA_METHODS else {}
    if model is not None and method in SURROGATE_METHODS:
        options['model'] = model
    if method in ('aa', 'sa'):
        plan_tour(points, time_limit=60.0, method=method)
    else:
        plan_tour(points, time_limit=60.0, method=method, seed=0, k_max=8, **options)
    return time.perf_counter() - t0


def _run_ea(points, r, method, seed, deadline, limit, on_progress, should_stop, options,
            parameters):
    ea = EAParameters(
        population_size=options.get('population_size', 100),
        tournament_size=options.get('tournament_size', 3),
        mutation_probability=options.get('mutation_probability', 0.8),
        elite_size=options.get('elite_size', 20))
    max_generations = _positive_int(options, 'max_generations', None)
    max_evaluations = _positive_int(options, 'max_evaluations', None)
    paper_timing = options.get('paper_timing', False)
    if not isinstance(paper_timing, bool):
        raise ValueError(f'paper_timing must be True or False; got {paper_timing!r}')
    n = len(points)
    seeds = np.random.SeedSequence(seed).spawn(2)
    if method == 'iwism-ea':
        population = np.tile(etsp_sequence(points), (ea.population_size, 1))
    else:
        population = random_population(n, ea.population_size, np.random.default_rng(seeds[0]))
        if method == 'mwism-ea':
            population[0] = etsp_sequence(points)
    if paper_timing:
        ea_deadline = deadline
    else:
        reserve = min(_IRIS_SHARE * limit, _IRIS_SECONDS_PER_TARGET * n)
        ea_deadline = deadline - reserve
    parameters = {**parameters, 'population_size': ea.population_size,
                  'tournament_size': ea.tournament_size,
                  'mutation_probability': ea.mutation_probability,
                  'elite_size': ea.elite_size, 'paper_timing': paper_timing,
                  'max_generations': max_generations, 'max_evaluations': max_evaluations}
    common = {'seed': seeds[1], 'deadline': ea_deadline, 'max_generations': max_generations,
              'max_evaluations': max_evaluations, 'should_stop': should_stop,
              'on_progress': on_progress}
    if method in SURROGATE_METHODS:
        model = options.get('model')
        if model is None or isinstance(model, str):
            model = load_model(model)
        elif not isinstance(model, SurrogateModel):
            raise ValueError(f'model must be a SurrogateModel, a path or None; got {model!r}')
        cache_size = _positive_int(options, 'cache_size', 1 << 20)
        estimator = TourEstimator(points, model, turning_radius=r, cache_size=cache_size)
        parameters.update(model='shipped' if options.get('model') is None else 'custom',
                          cache_size=cache_size)
        result = evolve(population, ea, surrogate=estimator, scale=r, **common)
    else:
        fitness_k_max = _positive_int(options, 'fitness_k_max', 16)
        parameters['fitness_k_max'] = fitness_k_max
        if method == 'wiris-ea':
            evaluate = WindowedIris(points, turning_radius=r, k_max=fitness_k_max).tour_estimate
        else:
            def evaluate(sequence):
                return solve_dtp(points, sequence, turning_radius=r, k_max=fitness_k_max,
                                 gap_tolerance=0.0).cost
        result = evolve(population, ea, evaluate=evaluate, **common)
    return result, parameters
