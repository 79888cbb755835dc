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
The planner front end: ``plan_tour`` (the methods: :mod:`~wism_planner.methods`) and ``warm_up``.

Methods (``method=``):

- ``'awism-ea'`` (the default): anytime memetic WiSM-EA: our Euclidean tour as
  incumbent, improved by 2-opt on the surrogate; that optimum, the incumbent and
  random permutations start the EA, LKH runs in a child process meanwhile (its tour
  joins the population when it arrives), and the EA's best gets another 2-opt; then
  the shortest tour so far is improved on true Dubins lengths
  (:mod:`~wism_planner.exact_search`, ``local_search_share`` of the search time);
  from 2000 targets on, the EA is left out; targets whose heading intervals constrain
  the headings are ordered by LKH on the path's ATSP instead, alternating with IRIS
  headings (:meth:`~wism_planner.methods.Run.alternate`);
- ``'wism-ea'``: the paper's WiSM-EA: the EA over sequences from random permutations
  with the windowing surrogate as fitness, then IRIS headings for the best sequence;
- ``'iwism-ea'``: the same, the initial population being the Euclidean TSP tour;
- ``'mwism-ea'``: the Euclidean TSP tour and N - 1 random permutations as the
  initial population;
- ``'wiris-ea'`` / ``'iris-ea'``: the EA with open-IRIS window costs (k_max 16,
  cached) or closed IRIS per sequence (k_max 16) as fitness;
- ``'baseline'``: the Euclidean TSP sequence (LKH's) with IRIS headings (defines C_r);
- ``'aa'``: the Alternating Algorithm on the Euclidean TSP sequence;
- ``'sa'``: the sampling-based GTSP transformation with ``samples`` headings each.

Every run goes through the same phases on one :class:`~wism_planner.budget.Deadline`:
construct (our Euclidean tour, then quick IRIS headings: the incumbent, within
milliseconds), lkh, search (the EA), memetic (awism-ea's local search on true
lengths), final (IRIS on the search's pick, or else the
incumbent's sequence, to the gap or the deadline).  ``time_limit`` is the whole
budget: the EA stops early enough for the final IRIS to finish within it.
"""

import itertools
import logging
import math
import threading
import time

import numpy as np

from . import kernel_cache
from .baselines import bisector_headings
from .budget import Deadline, StopReason
from .dtp import CLOCK_IN_KERNEL, leg_heading_tour, relative_gap
from .ea import check_seed
from .etsp import etsp_sequence, euclidean_tour, hilbert_order, lkh_available, start_at_zero
from .exact import MAX_TARGETS
from .exact_search import improve_tour
from .methods import Run
from .parameters import (check_plan_options, DEFAULT_METHOD, DEFAULT_TIME_LIMIT, EA_METHODS,
                         FitnessParameters, MemeticParameters, method_options, METHOD_PHASES,
                         METHODS, PHASES, PlanParameters, SearchLimits, SURROGATE_METHODS)
from .problem import Problem, tolerance_intervals
from .replan import initial_order, insert_missing, seedable
from .tour import PlanProgress, TICK_SECONDS, Tour
from .validation import check_positive_number

__all__ = ['check_plan_options', 'DEFAULT_METHOD', 'DEFAULT_TIME_LIMIT', 'EA_METHODS',
           'first_aid_tour', 'FitnessParameters', 'is_warm', 'MemeticParameters', 'method_options',
           'METHOD_PHASES', 'METHODS', 'PHASES', 'plan_tour', 'PlanParameters', 'PlanProgress',
           'SearchLimits', 'SURROGATE_METHODS', 'TICK_SECONDS', 'Tour', 'warm_up']

_LOG = logging.getLogger('wism_planner')

# A first-aid plan's interpreted kernels (kernel_cache.interpreted): about this many
# seconds per Dubins length; the leg-direction headings take 9 per target, the path's best
# cut and direction 6 per target; each is left out when it would take more than this share
# of the budget.  LKH gets this share of the budget where it needs at most that (about
# this many seconds per target, and at least the child's start); up to this many targets
# our own Euclidean tour, interpreted, is as short as LKH's (within 3 % at 50) and takes
# milliseconds, not the child's 0.1-0.2 s start.
_INTERPRETED_SECONDS_PER_LEG = 1e-4
_FIRST_AID_SHARE = 0.25
_FIRST_AID_LKH_SHARE = 0.5
_FIRST_AID_LKH_SECONDS_PER_TARGET = 1e-3
_FIRST_AID_LKH_SECONDS = 0.1
_FIRST_AID_OWN_TOUR_TARGETS = 20
#: What a first-aid plan's ``warnings`` say.
FIRST_AID_WARNING = ('a first-aid plan (no search, no compiled kernel yet): a Euclidean '
                     'order, headings along its legs')


def _merge_duplicates(points, intervals=None):
    """
    Return unique targets (first occurrences, input order) and (duplicate, kept) pairs.

    Targets are duplicates when their points and heading intervals are equal.
    """
    rows = points if intervals is None else np.column_stack([points, intervals])
    _, first, inverse = np.unique(rows, axis=0, return_index=True, return_inverse=True)
    kept_of = first[np.ravel(inverse)]
    merged = tuple((int(i), int(kept_of[i])) for i in np.flatnonzero(kept_of != np.arange(
        len(points))))
    return np.sort(first), merged


def _expand(sequence, headings, keep, merged, rotate=True):
    """
    Map a tour over unique points back to input indices, duplicates after their twin.

    ``rotate``: a closed tour without a start pose is rotated to start at target 0.
    """
    if not merged:
        full_sequence = np.asarray(keep, dtype=np.int64)[sequence]
        start = int(np.flatnonzero(full_sequence == 0)[0]) if rotate else 0
        return (np.roll(full_sequence, -start),
                np.roll(np.asarray(headings, dtype=np.float64), -start))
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
    start = full_sequence.index(0) if rotate else 0
    return (np.roll(np.array(full_sequence, dtype=np.int64), -start),
            np.roll(np.array(full_headings, dtype=np.float64), -start))


def plan_tour(points, *, time_limit: float, turning_radius: float = 1.0, start=None,
              end='closed', heading_intervals=None, initial=None,
              method: str = DEFAULT_METHOD, seed=None,
              parameters: PlanParameters | None = None, on_progress=None, should_stop=None,
              **options) -> Tour:
    """
    Plan a short Dubins path through ``points`` within ``time_limit`` seconds.

    By default a closed tour (the paper's problem); with ``start``, ``end`` and
    ``heading_intervals`` the path of a vehicle (:mod:`~wism_planner.problem`).  Every
    method searches visiting orders as closed tours; each order it finds is made a path
    by its best cut and direction (and the start pose inserted), whose headings IRIS
    finds over the whole path, poses and intervals included.  With every heading fixed
    (width 0) the problem is an asymmetric TSP on Dubins lengths: LKH solves it (any
    method); where the intervals constrain the headings, ``awism-ea`` orders the targets
    by LKH on that ATSP instead, alternating with IRIS headings
    (:meth:`~wism_planner.methods.Run.alternate`).

    Every method first holds an incumbent within milliseconds (our Euclidean tour with
    quick headings); what follows only replaces it by a shorter true-length tour, so
    the result is never longer than it (except ``'aa'`` and ``'sa'``: reference
    algorithms, reported as they are when they finish in time).  A phase that cannot
    finish within the budget is cut short, and ``tour.warnings`` says so.  A set of at
    most :data:`~wism_planner.exact.MAX_TARGETS` targets (after merging duplicates) is
    solved over every sequence by the search methods and returns once its optimum is
    proven (stop reason ``OPTIMAL``).  The first plan of a method in a process first
    compiles or loads its kernels (:func:`warm_up`, said once on the ``wism_planner``
    logger) before its clock starts: no compile counts against ``time_limit``.

    :param points: (n, 2) target positions in metres, n >= 1; (n, 3) adds each target's
        altitude z, which only rides along (``Tour.sample`` interpolates it).
    :param time_limit: total wall-clock budget in seconds, final IRIS included; required
        (an anytime search has no natural end, unlike ``solve_dtp``, whose optional
        limit only cuts a refinement that ends at ``k_max``).
    :param turning_radius: minimum turning radius in metres.
    :param start: None, or the vehicle's pose (x, y, heading rad[, z]) where the path begins.
    :param end: ``'closed'`` (back to the start pose with its heading; without one, a
        closed tour), ``'open'`` (ends at the last target, any heading) or a pose
        (x, y, heading) where the path ends.
    :param heading_intervals: None, or (n, 2) rows (low, width) of allowed headings
        per target in radians, counter-clockwise from low: width 0 fixes the heading,
        2 pi or more leaves it free.
    :param initial: None, or where to start from: a :class:`Tour` of an earlier set (or
        its ``to_dict`` record), whose targets are matched to these by position (within
        :data:`~wism_planner.replan.MATCH_TOLERANCE` m; it may have more, fewer or other
        targets), or a permutation of range(n).  Its order less the targets that left,
        the new ones inserted where they cost the least true length, is the incumbent
        (the result is never longer); ``awism-ea`` then improves it by the local search
        on true lengths alone, so the order changes only where that pays.  An earlier
        tour that shares fewer than half of the targets (and more than 10 are new) is
        ignored, with a warning.
    :param method: one of :data:`METHODS`.
    :param seed: int for reproducible runs, None for fresh randomness.
    :param parameters: a :class:`PlanParameters` (None: the defaults); ``options``
        change single options of it.
    :param on_progress: called with a :class:`PlanProgress` on every new incumbent,
        EA improvement and phase change (not for ``'aa'`` and ``'sa'``).
    :param should_stop: polled every few milliseconds in every phase; returning True
        ends the run with the incumbent (its final IRIS cut to one iteration).
    :param options: single options by name (:meth:`PlanParameters.declared`), e.g.
        ``population_size=50``: only those ``method`` reads
        (:func:`method_options`) are accepted.
    :raises ValueError: on empty or non-finite points (naming the index), unknown
        methods or options and invalid values (naming the argument: a start pose with
        NaN, an interval with a negative width, an unknown end).
    """
    t0 = time.perf_counter()
    problem = Problem(points, turning_radius, start, end, heading_intervals)
    limit = check_positive_number(time_limit, 'time_limit')
    parameters = check_plan_options(method, parameters, options)
    seed = check_seed(seed)
    if method not in _WARM and not getattr(_WARMING, 'active', False):
        # Once the arguments are valid, and outside the clock: the kernels compile (or
        # load from numba's cache).
        _LOG.info('wism_planner: loading the kernels of %s before the first plan', method)
        validated = time.perf_counter() - t0
        warm_up(method)
        t0 = time.perf_counter() - validated
    keep, merged = _merge_duplicates(problem.points, problem.heading_intervals)
    unique = problem.subset(keep)
    seed_order = None
    shared = 0
    if initial is not None:
        order, headings, matched = initial_order(problem, initial)
        if matched:
            # Input indices -> unique targets (a duplicate stands for its kept twin).
            unique_of = np.empty(problem.n, dtype=np.int64)
            unique_of[keep] = np.arange(len(keep))
            for duplicate, kept in merged:
                unique_of[duplicate] = unique_of[kept]
            _, first = np.unique(unique_of[order], return_index=True)
            at = np.sort(first)
            shared = len(at)
            if seedable(shared, unique.n):
                seed_order = insert_missing(unique, unique_of[order][at], headings[at])
    # 'aa' and 'sa' report no progress: their result may be longer than the incumbent,
    # whose cost the progress stream is.
    run = Run(unique, limit, should_stop, t0,
              None if method in ('aa', 'sa') else on_progress, parameters, method)
    run.initial = seed_order
    if initial is not None and seed_order is None:
        run.warnings.append(f'initial shares {shared} of {unique.n} targets: planned from '
                            'scratch')
    try:
        run.solve(method, seed)
    finally:
        run.close()
    run.settle()
    sequence, headings, cost, lower_bound = run.result()
    full_sequence, full_headings = _expand(sequence, headings, keep, merged,
                                           rotate=problem.closed and problem.start is None)
    for array in (full_sequence, full_headings):
        array.flags.writeable = False
    gap = math.nan if math.isnan(lower_bound) else relative_gap(cost, lower_bound)
    return Tour(points=problem.points, sequence=full_sequence, headings=full_headings,
                cost=float(cost), lower_bound=float(lower_bound), gap=float(gap),
                estimate=float(run.estimate), evaluations=int(run.evaluations),
                generations=int(run.generations), elapsed=time.perf_counter() - t0,
                method=method, turning_radius=problem.turning_radius, time_limit=limit,
                stop_reason=run.stop_reason, parameters=run.parameters, merged=merged,
                warnings=tuple(run.warnings), search_stop_reason=run.search_reason,
                final_stop_reason=run.final_reason, history=tuple(run.history),
                start=problem.start, end=problem.end,
                heading_intervals=problem.heading_intervals, altitudes=problem.altitudes)


def first_aid_tour(points, *, time_limit: float, turning_radius: float = 1.0, start=None,
                   end='closed', heading_intervals=None, should_stop=None) -> Tour:
    """
    Plan a valid path at once, without compiling anything: for when kernels still compile.

    The same problem and arguments as :func:`plan_tour` (no method, no search): a
    Euclidean order (our own up to 20 targets, LKH's above, a Hilbert curve's without LKH
    or time for it), the headings of the best tour over each target's leg directions
    (chord bisectors where the budget is short), moved into their intervals, and the
    path's best cut and direction where the budget allows.  Every kernel runs interpreted
    (:func:`~wism_planner.kernel_cache.interpreted`), about a hundred times slower than
    compiled but with nothing to compile: the node plans with it while a method's
    kernels compile (a first start after an install or an upgrade).  On the same sets, 2.0
    (n = 25) and 2.3 (n = 100) times as long as ``awism-ea``'s 1 s paths
    (``benchmarks/service.py`` on an empty cache); no lower bound (NaN); stop reason
    ``DONE``; ``warnings`` holds :data:`FIRST_AID_WARNING`.  ``should_stop`` (True: stop)
    is polled while LKH runs, which it ends; the rest takes milliseconds per hundred
    targets.

    :raises ValueError: as :func:`plan_tour` does, for the same arguments.
    """
    t0 = time.perf_counter()
    problem = Problem(points, turning_radius, start, end, heading_intervals)
    limit = check_positive_number(time_limit, 'time_limit')
    deadline = Deadline(limit, should_stop, start=t0)
    keep, merged = _merge_duplicates(problem.points, problem.heading_intervals)
    unique = problem.subset(keep)
    n = unique.n
    r = unique.turning_radius

    def affordable(legs):
        return _INTERPRETED_SECONDS_PER_LEG * legs <= _FIRST_AID_SHARE * deadline.remaining()

    with kernel_cache.interpreting():
        sequence = None
        if n <= _FIRST_AID_OWN_TOUR_TARGETS:
            sequence = euclidean_tour(unique.points, deadline.share(_FIRST_AID_LKH_SHARE))
        elif lkh_available() and _FIRST_AID_LKH_SHARE * deadline.remaining() >= \
                max(_FIRST_AID_LKH_SECONDS_PER_TARGET * n, _FIRST_AID_LKH_SECONDS):
            sequence = etsp_sequence(unique.points, deadline=deadline.share(
                _FIRST_AID_LKH_SHARE))
        if sequence is None:
            sequence = start_at_zero(hilbert_order(unique.points))
        if n == 1:
            headings = unique.intervals()[:, 0] % (2.0 * math.pi)
        elif n > 2 and affordable(9 * n):
            headings = np.empty(n)
            kernel_cache.interpreted(leg_heading_tour)(
                np.ascontiguousarray(unique.points[sequence] / r), True, headings)
        else:
            headings = bisector_headings(unique.points, sequence)
        if (not unique.closed or unique.start is not None) and affordable(6 * n):
            sequence, headings, cost = unique.embed(sequence, headings)
        else:
            headings = unique.clamp(sequence, headings)
            cost = unique.path_length(sequence, headings)
    full_sequence, full_headings = _expand(sequence, headings, keep, merged,
                                           rotate=problem.closed and problem.start is None)
    for array in (full_sequence, full_headings):
        array.flags.writeable = False
    return Tour(points=problem.points, sequence=full_sequence, headings=full_headings,
                cost=float(cost), lower_bound=math.nan, gap=math.nan, estimate=math.nan,
                evaluations=0, generations=0, elapsed=time.perf_counter() - t0,
                method='first-aid', turning_radius=r, time_limit=limit,
                stop_reason=StopReason.DONE, merged=merged, warnings=(FIRST_AID_WARNING,),
                start=problem.start, end=problem.end,
                heading_intervals=problem.heading_intervals, altitudes=problem.altitudes)


def _warm_requests(method: str):
    """Yield (points, keywords) of plans that take every branch ``method`` can take."""
    rng = np.random.default_rng(0)
    # Enough targets for every kernel: the surrogate's 2-opt needs 4 w + 2.
    points = rng.uniform(-3.0, 3.0, (16, 2))
    intervals = tolerance_intervals(rng.uniform(0.0, 2.0 * math.pi, len(points)), 0.5)
    fixed = np.column_stack([intervals[:, 0], np.zeros(len(points))])
    yield points, {}
    # A small set from a start pose, which every method solves over every sequence: the
    # exact solver reads the clock (in an object-mode block off Linux, which numba
    # compiles at its first run in a process; it has no cache to load it from).
    yield points[:3], {'start': (0.0, 0.0, 0.0)}
    # Duplicates, and a start pose on a target.
    yield np.vstack([points, points[:2]]), {'start': (*points[0], 0.0)}
    # The vehicle's paths: a start pose (a depot in the closed tours), the end modes,
    # intervals, all headings fixed (an ATSP).
    yield points, {'start': (0.0, 0.0, 0.0)}
    yield points, {'start': (0.0, 0.0, 0.0), 'end': 'open', 'heading_intervals': intervals}
    yield points, {'end': (1.0, 1.0, 1.0)}
    yield points, {'heading_intervals': fixed}
    # Small sets, solved over every sequence: one to MAX_TARGETS targets, each end.
    for n in (1, 2, 3, MAX_TARGETS):
        for end in ('closed', 'open', (1.0, 1.0, 1.0)):
            yield points[:n], {'end': end}
            yield points[:n], {'start': (0.0, 0.0, 0.0), 'end': end,
                               'heading_intervals': intervals[:n]}
        yield points[:n], {'heading_intervals': fixed[:n]}


_WARM = set()
# How much lower the compiling processes run while the caller plans beside them.
_NICENESS = 10
_WARM_LOCK = threading.Lock()
_WARMING = threading.local()


def is_warm(method: str) -> bool:
    """Return whether this process has compiled or loaded the kernels of ``method``."""
    return method in _WARM


def warm_up(method: str = DEFAULT_METHOD, model=None, on_compile=None) -> float:
    """
    Compile or load the kernels ``method`` uses, on tiny instances; returns seconds.

    The first call of a numba kernel in a process compiles it (or loads it from the
    cache); plans of every branch a request can take (small sets, the end modes,
    intervals, duplicates, a replan) do that here, or, where an earlier warm-up left a
    record of their signatures (:mod:`~wism_planner.kernel_cache`), loading those does.
    On an empty cache, child processes on every core compile the method's kernels first
    (:func:`~wism_planner.kernel_cache.precompile`).  :func:`plan_tour` calls it before
    its clock starts when a method is not warm yet.  ``on_compile`` is called once the
    warm-up finds that numba's cache lacks the method's kernels, before it compiles them;
    the compiling processes then run at a lower priority (nice 10), for a caller that
    plans meanwhile (the service's first-aid paths).
    """
    t0 = time.perf_counter()
    options = {} if method in ('aa', 'sa') else {'seed': 0, 'k_max': 8}
    if method in EA_METHODS:
        options['max_generations'] = 1
    if model is not None and method in SURROGATE_METHODS:
        options['model'] = model
    with _WARM_LOCK:
        _WARMING.active = True
        try:
            recorded = kernel_cache.load(method, model is not None)
            if not recorded:
                kernel_cache.precompile(method, on_compile=on_compile,
                                        niceness=0 if on_compile is None else _NICENESS)
            tour = None
            # With the record's kernels loaded, the first plan does what else is done once
            # per process (imports, the default model), the second, where the exact
            # solver's clock is an object-mode block, compiles that.
            for points, keywords in itertools.islice(
                    _warm_requests(method), (1 if CLOCK_IN_KERNEL else 2) if recorded else None):
                planned = plan_tour(points, time_limit=60.0, method=method, **keywords,
                                    **options)
                tour = planned if tour is None else tour
                planned.sample(0.5)
            if method == 'awism-ea' and not recorded:
                # A replan, and the kicks (a capped run above only descends).
                plan_tour(tour.points[1:], time_limit=60.0, initial=tour, **options)
                improve_tour(tour.points, tour.sequence, tour.headings, deadline=Deadline(60.0),
                             max_kicks=1)
            if not recorded and kernel_cache.compiled_here() == 0:
                # Every kernel came from numba's cache (the children compiled what it
                # lacked): only those called from Python have signatures, and the record
                # stays valid while the cache does.
                kernel_cache.record(method, model is not None)
        finally:
            _WARMING.active = False
        _WARM.add(method)
    return time.perf_counter() - t0
