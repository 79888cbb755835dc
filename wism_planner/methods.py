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
The methods' phases around one deadline and one incumbent (:class:`Run`).

:func:`~wism_planner.solver.plan_tour` builds one :class:`Run` per call and calls
:meth:`Run.solve`, which picks the method's own routine; the phases (construct, lkh,
search, memetic, final) are shared by them.  The constants below are the budget's
shares and per-target costs, each with the measurement behind it.
"""

import math
import time

import numpy as np

from .baselines import alternating_headings, bisector_headings, sampled_tour, tour_length
from .budget import Deadline, StopReason
from .dtp import leg_heading_tour, relative_gap, solve_dtp
from .ea import evolve, random_population
from .etsp import (euclidean_tour, lkh_available, solve_atsp, start_at_zero, start_etsp,
                   warn_lkh_missing)
from .exact import MAX_TARGETS, solve_exact
from .exact_search import BackgroundSearch, next_round, search_round
from .local_search import surrogate_two_opt
from .parameters import EA_METHODS, method_options, SURROGATE_METHODS
from .surrogate import load_model, SurrogateModel, TourEstimator
from .threads import ThreadTeam
from .tour import PlanProgress, TICK_SECONDS
from .windows import keys_fit, WindowedIris

# Seconds of final IRIS reserved per target when the budget is shared with the EA; the
# reserve is capped at a quarter of the budget (IRIS is anytime).  From the search's tour
# the final IRIS reaches its gap in 0.6-1.6 ms per target (n = 50-1000); what a larger
# reserve leaves unused, the local search gains more with: 6 ms per target against 1 ms,
# side by side, mean C_r d = 1 / 10: n = 100 at 1 s 0.499 / 0.343 -> 0.495 / 0.340, n = 500
# at 5 s 0.463 / 0.269 -> 0.458 / 0.264, n = 2000 at 10 s (those plans ended after 3.4-3.9 s)
# 0.491 / 0.295 -> 0.453 / 0.258.
_IRIS_SECONDS_PER_TARGET = 0.001
_IRIS_SHARE = 0.25
# From this many targets on the EA barely moves in seconds while IRIS still shortens
# the incumbent by percents: the cap rises to _IRIS_LARGE_SHARE at _IRIS_LARGE_N.
_IRIS_SMALL_N = 500
_IRIS_LARGE_N = 2000
_IRIS_LARGE_SHARE = 0.8
# The final IRIS's first iterations cannot be cut (two lower bounds): about this many
# seconds per target are always reserved for them.
_IRIS_MIN_SECONDS_PER_TARGET = 5e-6
# Setting up the EA (a random population, the surrogate, the first evaluation) costs
# about this many seconds per target, plus this many per target and individual; the
# search is left out when the budget before the final reserve cannot cover it.
_EA_SETUP_SECONDS_PER_TARGET = 3e-6
_EA_SETUP_SECONDS_PER_GENE = 2e-8
# The exact fitnesses (open IRIS per window, closed IRIS) cost this much per target for
# the one evaluation that cannot be cut.
_EXACT_SETUP_SECONDS_PER_TARGET = 6e-4
# The incumbent's own Euclidean tour may take this share of the budget at most.
_CONSTRUCT_SHARE = 0.1
# Quick headings (the incumbent's, and true lengths of the EA's best during the
# search): IRIS to this gap or k_max, in at most this share of the time left; skipped
# when less than this many seconds per target remain (the first IRIS iteration runs
# in full).
_QUICK_K_MAX = 16
_QUICK_GAP = 0.02
_QUICK_SHARE = 0.2
_QUICK_SECONDS_PER_TARGET = 2e-4
# During the EA, the true length of its best sequence is measured at most this often
# (s), and with at most this share of the search's time.
_TRUE_LENGTH_PERIOD = 0.5
_TRUE_LENGTH_SHARE = 0.03
# Methods that wait for LKH, and the share of the time before the final reserve that
# LKH may take; awism-ea runs it beside the EA for the whole search instead.
_LKH_WAIT_SHARE = {'baseline': 1.0, 'aa': 1.0, 'iwism-ea': 0.5, 'mwism-ea': 0.5}
# awism-ea's 2-opts on the surrogate (before and after the EA) may take this share of the
# search time left (before the final IRIS's reserve; of all the time left where it is the
# search, from _IRIS_LARGE_N on).  It converges in about 0.5 ms per target (n = 1000:
# 0.47-0.50 s, n = 2000: 0.7-1.1 s).  A share of all the time left (the reserve too) left
# the memetic step too little to finish its first descent at n = 1000-1500 in 2 s.
_TWO_OPT_SHARE = 0.3
# awism-ea's local search on true lengths works in rounds (IRIS, then the local search
# from its headings) of at least this many seconds, a quarter of its time if longer.
_MEMETIC_ROUND_SECONDS = 0.5
# The share of the final IRIS's reserve that the memetic step's first descent may take
# to finish.
_DESCENT_BORROW = 0.5
# Fixed headings: the asymmetric Dubins matrix is built for at most this many targets.
_ATSP_MAX_TARGETS = 2000
# The heading-aware ATSP (awism-ea on targets with heading intervals): its IRIS's
# resolution and gap per round, and the least relative gain of a round that goes on.
_ALTERNATE_K_MAX = 64
_ALTERNATE_GAP = 5e-3
_ALTERNATE_GAIN = 1e-4
# LKH's time for a good tour of the path's ATSP, per pair of targets (n = 100: 0.19 s,
# 500: 4.3 s; cut short, its tour is far longer), and the share of the budget that the
# first one may take when awism-ea alternates.
_ATSP_SECONDS_PER_PAIR = 2e-5
_ALTERNATE_ATSP_SHARE = 0.5
# The constrained share (mean of 1 - width / 2 pi over the targets) from which awism-ea
# alternates instead of searching closed tours with its surrogate.
_ALTERNATE_SHARE = 0.075
# awism-ea leaves LKH out when the search has less than this many seconds per target:
# LKH could not finish (with Delaunay candidates it takes about 1 ms per target).
_LKH_SECONDS_PER_TARGET = 5e-4


class Run:
    """
    The phases of one plan_tour call around one deadline and one incumbent.

    The incumbent is the shortest tour so far by its true length, measured here:
    phases offer (sequence, headings) candidates and it keeps the shorter.  For a
    vehicle's problem (not :attr:`Problem.plain`) the phases still search closed tours
    (the incumbent above); each tour offered is also made a path
    (:meth:`Problem.embed`), and the shortest path is the result (``path``).  A closed
    path from a start pose is a closed tour through the start's position too: the
    searched tours hold it as one more location (``depot``), so LKH, the surrogate and
    the local search see where the path begins.
    """

    def __init__(self, problem, time_limit, should_stop, start, on_progress, parameters,
                 method):
        self.problem = problem
        self.depot = None
        # Writable, as the depot's stack is: a read-only array is another numba signature
        # (a second compile of every kernel it reaches).
        self.points = problem.points.copy()
        if problem.closed and problem.start is not None and problem.n > 3 and \
                not np.any(np.all(problem.points == problem.start[:2], axis=1)):
            self.depot = problem.n
            self.points = np.vstack([problem.points, [problem.start[:2]]])
        self.r = problem.turning_radius
        self.n = len(self.points)
        # The searched tours' heading intervals (None: all free): the targets', and the
        # depot's fixed start heading.
        self.proxy_intervals = problem.heading_intervals
        if self.depot is not None:
            self.proxy_intervals = np.vstack([problem.intervals(),
                                              [[problem.start[2] % (2.0 * math.pi), 0.0]]])
        self.vehicle = not problem.plain
        # The best path of a vehicle's problem: sequence, headings, length, lower bound.
        self.path = None
        self._should_stop = should_stop
        # Every phase polls the deadline's cancel check: the heartbeat rides on it.
        self.deadline = Deadline(time_limit, self._poll, start=start)
        self.on_progress = on_progress
        self.params = parameters
        values = parameters.options()
        # What the method read, for Tour.parameters (a model object is not a record).
        self.parameters = {name: values[name] for name in method_options(method)}
        if 'model' in self.parameters and method in SURROGATE_METHODS:
            self.parameters['model'] = 'shipped' if values['model'] is None else 'custom'
        self.sequence = self.headings = None
        self.cost = math.inf
        self.lower_bound = math.nan
        self.phase = 'construct'
        self.estimate = math.nan
        self.generations = self.evaluations = 0
        self.stop_reason = StopReason.DONE
        self.search_reason = self.final_reason = None
        self.warnings = []
        # (elapsed s, true length m) at every new incumbent.
        self.history = []
        self._last_report = -math.inf
        self._lkh = None
        self.pick = None
        # (sequence, headings) of the targets to start from (plan_tour's initial), or None.
        self.initial = None
        self.stall_time = parameters.stall_time
        # Whether the search stalled (ended early, stall_time), or the caller cancelled.
        self.stalled = self.cancelled_by_caller = False

    # The incumbent and progress.

    def report(self, phase=None, tick=False):
        if phase is not None:
            self.phase = phase
        if self.on_progress is not None:
            self._last_report = time.perf_counter()
            self.on_progress(PlanProgress(
                elapsed=self.deadline.elapsed(), phase=self.phase, best_cost=self.best_cost(),
                best_estimate=self.estimate, generation=self.generations,
                evaluations=self.evaluations, tick=tick))

    def _poll(self) -> bool:
        self.tick()
        if self._should_stop is not None and bool(self._should_stop()):
            self.cancelled_by_caller = True
            return True
        if self.stall_time > 0.0 and not self.stalled and self.phase != 'final':
            last = self.history[-1][0] if self.history else 0.0
            self.stalled = self.deadline.elapsed() - last >= self.stall_time
        # A stalled search ends as if cancelled; the final IRIS resumes (resume_final).
        return self.stalled and self.phase != 'final'

    def resume_final(self):
        """After a stalled search, give the final IRIS the rest of the budget."""
        if self.stalled and not self.cancelled_by_caller:
            deadline = Deadline(None, self._poll, start=self.deadline.start)
            deadline.end = self.deadline.end
            self.deadline = deadline

    def settle(self):
        """Name a stall as the reason of the phases that it ended."""
        if self.stalled and not self.cancelled_by_caller:
            if self.stop_reason == StopReason.CANCELLED:
                self.stop_reason = StopReason.STALLED
            if self.search_reason == StopReason.CANCELLED:
                self.search_reason = StopReason.STALLED

    def tick(self):
        """Report a heartbeat if nothing was reported for TICK_SECONDS (once a tour exists)."""
        if self.on_progress is not None and self.sequence is not None and \
                time.perf_counter() - self._last_report >= TICK_SECONDS:
            self.report(tick=True)

    def best_cost(self) -> float:
        """Return the true length (m) of the result so far: the path's or the tour's."""
        if not self.vehicle:
            return self.cost
        return math.inf if self.path is None else self.path[2]

    def result(self):
        """Return (sequence, headings, cost, lower bound) of the plan."""
        if self.vehicle:
            return self.path
        return self.sequence, self.headings, self.cost, self.lower_bound

    def offer_path(self, sequence, headings, lower_bound=math.nan, cost=None) -> bool:
        """Keep the path (sequence, headings in their intervals) if it is the shortest."""
        sequence = np.asarray(sequence, dtype=np.int64)
        if cost is None:
            cost = self.problem.path_length(sequence, headings)
        old = self.path
        bound = lower_bound
        if old is not None and np.array_equal(sequence, old[0]):
            # A bound proven for the sequence holds whatever its headings.
            bound = float(np.fmax(old[3], lower_bound))
            if not cost < old[2]:
                self.path = (*old[:3], bound)
                return False
        elif old is not None and not cost < old[2]:
            return False
        self.path = (sequence.copy(), np.array(headings, dtype=np.float64), float(cost), bound)
        self.history.append((self.deadline.elapsed(), float(cost)))
        self.report()
        return True

    def offer(self, sequence, headings, lower_bound=math.nan) -> bool:
        """
        Keep (sequence, headings) if it is shorter than the incumbent.

        For a vehicle's problem the tour's best path is offered too (the tour's lower
        bound is not the path's: it is not passed on).
        """
        sequence = np.asarray(sequence, dtype=np.int64)
        if self.depot is not None:
            # The depot is the start pose: its heading is the start's.
            headings = np.array(headings, dtype=np.float64)
            headings[sequence == self.depot] = self.problem.start[2]
        if self.vehicle:
            path_sequence, path_headings, path_cost = self.problem.embed(
                *self.targets_of(sequence, headings))
            self.offer_path(path_sequence, path_headings, cost=path_cost)
        same = self.sequence is not None and np.array_equal(sequence, self.sequence)
        if same and not lower_bound <= self.lower_bound:
            # A bound proven for the sequence holds whatever its headings.
            self.lower_bound = lower_bound if math.isnan(self.lower_bound) else \
                max(self.lower_bound, lower_bound)
        cost = tour_length(self.points, sequence, headings, self.r)
        if not cost < self.cost:
            return False
        if not same:
            self.lower_bound = lower_bound
        self.sequence = sequence.copy()
        self.headings = np.mod(np.asarray(headings, dtype=np.float64), 2.0 * math.pi)
        self.cost = cost
        if not self.vehicle:
            self.history.append((self.deadline.elapsed(), cost))
            self.report()
        return True

    def offer_result(self, sequence, headings, lower_bound=math.nan) -> bool:
        """Offer a result of the problem itself: a path (vehicle) or a plain closed tour."""
        if self.vehicle:
            return self.offer_path(sequence, headings, lower_bound)
        return self.offer(sequence, headings, lower_bound)

    def targets_of(self, sequence, headings):
        """Return a searched tour as the targets' cyclic order from the depot, and headings."""
        if self.depot is None:
            return sequence, headings
        shift = -int(np.flatnonzero(np.asarray(sequence) == self.depot)[0])
        return np.roll(sequence, shift)[1:], np.roll(headings, shift)[1:]

    def cut(self, what):
        """Record that ``what`` did not finish: time ran out, or the caller cancelled."""
        if self.deadline.cancelled():
            self.stop_reason = StopReason.CANCELLED
        else:
            self.stop_reason = StopReason.TIME_LIMIT
            self.warnings.append(f'{what} did not finish within time_limit = '
                                 f'{self.deadline.end - self.deadline.start:g} s')

    # Phases.

    def construct(self):
        """Build the incumbent: our Euclidean tour, its first headings, then quick IRIS ones."""
        sequence = euclidean_tour(self.points, self.deadline.share(_CONSTRUCT_SHARE))
        self.first_headings(sequence)
        self.quick_headings(sequence)

    def seed_incumbent(self):
        """Offer the initial order (plan_tour's ``initial``) as the incumbent, quick IRIS too."""
        sequence, headings = self.initial
        if self.vehicle:
            headings = self.problem.clamp(sequence, headings)
            self.offer_path(sequence, headings)
            if self.deadline.remaining() >= _QUICK_SECONDS_PER_TARGET * self.n:
                path_headings, solution = self.problem.solve_headings(
                    sequence, headings, k_max=_QUICK_K_MAX, gap_tolerance=_QUICK_GAP,
                    time_limit=max(self.deadline.share(_QUICK_SHARE).remaining(), 1e-4),
                    should_stop=self.deadline.cancelled)
                self.offer_path(sequence, path_headings, solution.lower_bound)
                headings = path_headings
        if self.depot is not None:
            sequence = np.concatenate([[self.depot], sequence])
            headings = np.concatenate([[self.problem.start[2]], headings])
        self.offer(sequence, headings)
        self.quick_headings(sequence)

    def first_headings(self, sequence):
        """
        Offer ``sequence`` with headings found in O(n) Dubins lengths, before any IRIS.

        Chord bisectors, and the best tour over each target's leg directions: straight
        through runs of close targets, where bisectors need loops (n = 2000, d = 1:
        about half the length, in 2.5 ms).
        """
        self.offer(sequence, bisector_headings(self.points, sequence))
        headings = np.empty(self.n)
        leg_heading_tour(np.ascontiguousarray(self.points[sequence] / self.r), True, headings)
        self.offer(sequence, headings)

    def quick_headings(self, sequence, share=_QUICK_SHARE) -> bool:
        """Offer ``sequence`` with quick IRIS headings if the budget allows them."""
        if self.deadline.expired() or \
                self.deadline.remaining() < _QUICK_SECONDS_PER_TARGET * self.n:
            return False
        solution = solve_dtp(self.points, sequence, turning_radius=self.r, k_max=_QUICK_K_MAX,
                             heading_intervals=self.proxy_intervals,
                             gap_tolerance=_QUICK_GAP,
                             time_limit=max(self.deadline.share(share).remaining(), 1e-4),
                             should_stop=self.deadline.cancelled,
                             initial_headings=self.inherited_headings(sequence))
        return self.offer(sequence, solution.headings, solution.lower_bound)

    def inherited_headings(self, sequence):
        """
        Return the incumbent's heading at each target of ``sequence``, or None.

        A new sequence mostly keeps the incumbent's neighbours (the EA's best, LKH's
        tour), so its headings are a good start where nothing changed; travelled the
        other way round, each heading turns by pi.
        """
        if self.sequence is None:
            return None
        if np.array_equal(sequence, self.sequence):
            return self.headings
        by_target = np.empty(self.n)
        by_target[self.sequence] = self.headings
        forward = by_target[sequence]
        backward = np.mod(forward + math.pi, 2.0 * math.pi)
        if tour_length(self.points, sequence, backward, self.r) < \
                tour_length(self.points, sequence, forward, self.r):
            return backward
        return forward

    def start_lkh(self, deadline):
        try:
            self._lkh = start_etsp(self.points, deadline=deadline)
        except ImportError:
            # A missing extra is the installation's, not this plan's: said once.
            warn_lkh_missing()

    def lkh_tour(self, wait):
        """Return the LKH sequence (from 0) once it arrived, waiting if ``wait``; else None."""
        if self._lkh is None:
            return None
        try:
            tour = self._lkh.wait() if wait else self._lkh.poll()
        except RuntimeError as error:
            # A child that died, failed or answered nonsense costs its tour, not the plan.
            self.close()
            self.warnings.append(f'LKH failed and was left out: {error}')
            return None
        if tour is None:
            if wait or self._lkh.deadline.expired():
                self._lkh.close()
                self._lkh = None
                self.cut('LKH')
            return None
        self._lkh = None
        sequence = start_at_zero(tour)
        self.report('lkh')
        if not self.quick_headings(sequence):
            self.first_headings(sequence)
        return sequence

    def close(self):
        if self._lkh is not None:
            self._lkh.close()
            self._lkh = None

    def final(self, unbounded=False):
        """
        Run IRIS to the gap or the deadline on the search's pick, else the incumbent's.

        Then on the incumbent if the pick's tour did not replace it and it has no bound
        yet (a shorter tour of the local search, for instance), even without time left:
        IRIS's first iterations, kept back from the pick's, bound it.  A vehicle's best
        path gets its IRIS also while time is left.  ``unbounded`` (the paper's timing):
        IRIS runs to the gap on the pick, then on the incumbent unless its bound meets it.

        The search's pick is the EA's best sequence: quick headings may rank it behind
        an older one, while full IRIS headings seldom do.  It starts from the
        incumbent's headings and replaces the incumbent only if it ends shorter.
        """
        self.report('final')
        self.resume_final()
        sequence = self.sequence if self.pick is None else self.pick
        limit = 1e-4 if self.deadline.cancelled() else self.deadline.remaining()
        unbounded_incumbent = math.isnan(self.path[3]) if self.vehicle else \
            math.isnan(self.lower_bound) and not np.array_equal(sequence, self.sequence)
        if self.pick is not None and unbounded_incumbent:
            # The first iterations of the incumbent's IRIS (see below).
            limit -= _IRIS_MIN_SECONDS_PER_TARGET * self.n
        solution = solved = None

        def settled(bound, cost):
            # Whether the incumbent's bound spares it an IRIS once time is up: any bound,
            # or with ``unbounded`` one within the gap.
            return not math.isnan(bound) and (
                not unbounded or relative_gap(cost, bound) <= self.params.final.gap_tolerance)

        def budget(seconds):
            # An IRIS's time limit: none under the paper's timing, else at least 0.1 ms.
            return None if unbounded else max(seconds, 1e-4)

        iris = {'k_max': self.params.final.k_max,
                'gap_tolerance': self.params.final.gap_tolerance,
                'time_limit': budget(limit),
                'should_stop': self.deadline.cancelled}
        if self.vehicle:
            # IRIS on the whole path: the pick's best path, then, while time is left (or
            # while it has no bound), the best path so far (its headings were only moved
            # into their intervals).
            candidates = [self.path[:2]]
            if self.pick is not None:
                candidates.insert(0, self.problem.embed(
                    *self.targets_of(sequence, self.inherited_headings(sequence)))[:2])
            for path_sequence, path_headings in candidates:
                if solution is not None and (
                        np.array_equal(path_sequence, solved) or self.deadline.cancelled() or
                        self.deadline.expired() and settled(self.path[3], self.path[2])):
                    continue
                headings, solution = self.problem.solve_headings(path_sequence, path_headings,
                                                                 **iris)
                self.offer_path(path_sequence, headings, solution.lower_bound)
                if self.problem.heading_intervals is not None:
                    # Never longer than the same order at the intervals' middle headings
                    # (the targets' own headings of a tolerance).
                    middle = self.problem.heading_intervals[path_sequence]
                    self.offer_path(path_sequence,
                                    np.mod(middle[:, 0] + 0.5 * middle[:, 1], 2.0 * math.pi))
                solved = path_sequence
                iris['time_limit'] = budget(self.deadline.remaining())
        else:
            # The pick, then the incumbent if it is another sequence and not settled (a
            # shorter tour of the local search than the pick's, without a bound).
            while True:
                solution = solve_dtp(self.points, sequence, turning_radius=self.r,
                                     initial_headings=self.inherited_headings(sequence),
                                     **iris)
                self.offer(sequence, solution.headings, solution.lower_bound)
                if np.array_equal(sequence, self.sequence) or \
                        settled(self.lower_bound, self.cost) or self.deadline.cancelled():
                    break
                sequence = self.sequence
                iris['time_limit'] = budget(self.deadline.remaining())
        self.final_reason = solution.stop_reason
        return solution.stop_reason

    def solve_small(self):
        """
        Solve a set of at most :data:`~wism_planner.exact.MAX_TARGETS` over every sequence.

        The incumbent (from 4 targets on) bounds the search; the result's lower bound
        holds for every sequence, and the stop reason is ``OPTIMAL`` once it proves the
        result within the final ``gap_tolerance``.
        """
        if self.problem.n > 3:
            self.construct()
        else:
            # The incumbent: input order with chord headings.
            order = np.arange(self.problem.n)
            self.offer_result(order, self.problem.clamp(
                order, bisector_headings(self.problem.points, order)))
        self.report('final')
        result = solve_exact(self.problem, self.deadline, upper_bound=self.best_cost(),
                             k_max=self.params.final.k_max,
                             gap_tolerance=self.params.final.gap_tolerance,
                             on_path=lambda sequence, headings, *_: self.offer_result(
                                 sequence, headings))
        if self.vehicle:
            self.path = (*self.path[:3], min(result.lower_bound, self.path[2]))
        else:
            self.lower_bound = min(result.lower_bound, self.cost)
        self.stop_reason = self.search_reason = self.final_reason = result.stop_reason

    def atsp_order(self, headings, deadline, what=None):
        """
        Return the targets' order of LKH on the path's ATSP (:meth:`Problem.leg_weights`).

        ``headings`` (one per target) fix the legs' ends, None moves each leg's chord
        into its intervals.  None when LKH is missing, fails (a warning) or runs out of
        ``deadline`` (then ``what``, unless None, is recorded as cut).
        """
        problem = self.problem
        weights = problem.leg_weights(headings, deadline)
        try:
            tour = None if weights is None else solve_atsp(weights, deadline=deadline)
        except ImportError:
            warn_lkh_missing()
            return None
        except RuntimeError as error:
            self.warnings.append(f'LKH failed and was left out: {error}')
            return None
        if tour is None:
            if what is not None:
                self.cut(what)
            return None
        tour = np.asarray(tour, dtype=np.int64)
        if problem.depot:
            tour = np.roll(tour, -int(np.flatnonzero(tour == problem.n)[0]))[1:]
        return tour

    def solve_atsp(self):
        """Order fixed-heading targets by LKH on the ATSP; kept if shorter than the incumbent."""
        self.report('lkh')
        problem = self.problem
        if problem.n > _ATSP_MAX_TARGETS:
            self.warnings.append(f'fixed headings: {problem.n} targets exceed the ATSP limit of '
                                 f'{_ATSP_MAX_TARGETS}; the Euclidean order is kept')
            return
        headings = problem.intervals()[:, 0] % (2.0 * math.pi)
        order = self.atsp_order(headings, self.deadline, 'the fixed-heading ATSP')
        if order is not None:
            self.offer_path(order, headings[order])

    def atsp_fits(self, seconds: float) -> bool:
        """Whether LKH is expected to solve the path's ATSP well within ``seconds``."""
        return self.problem.n <= _ATSP_MAX_TARGETS and \
            _ATSP_SECONDS_PER_PAIR * self.problem.n ** 2 <= seconds

    def alternates(self) -> bool:
        """
        Whether awism-ea alternates ATSP orders and IRIS headings (:meth:`alternate`).

        It does when the targets' intervals constrain enough of the headings (a mean
        of 1 - width / 2 pi of at least _ALTERNATE_SHARE: measured at n = 100, d = 1,
        intervals of +- pi/8 on 10 % of the targets it is 10 % shorter than the
        surrogate's search, on 5 % 5 % longer), LKH is there and the ATSP fits.
        """
        intervals = self.problem.heading_intervals
        budget = self.deadline.end - self.deadline.start
        if intervals is None or not self.atsp_fits(_ALTERNATE_ATSP_SHARE * budget) or \
                self.counted() or not lkh_available():
            return False
        constrained = 1.0 - np.minimum(intervals[:, 1], 2.0 * math.pi) / (2.0 * math.pi)
        return float(np.mean(constrained)) >= _ALTERNATE_SHARE

    def alternate(self, end):
        """
        Alternate orders and headings until ``end``, or until a round gains nothing.

        The order: LKH on the path's ATSP with each target at its heading of the best
        path (the first round: every leg along its chord, moved into the intervals); the
        headings: IRIS over that order's path.  Each step offers a true path (the ATSP's
        tour at the old headings, then IRIS from them), and the best path only shortens.
        Only a first round that LKH could not finish is a cut.
        """
        deadline = self.deadline.until(end)
        self.report('search')
        headings = None
        while not deadline.expired():
            before = self.path[2]
            order = self.atsp_order(headings, deadline,
                                    'the heading-aware ATSP' if headings is None else None)
            if order is None or deadline.expired():
                return
            start = None if headings is None else headings[order]
            if start is not None:
                self.offer_path(order, start)
            path_headings, solution = self.problem.solve_headings(
                order, start, k_max=_ALTERNATE_K_MAX, gap_tolerance=_ALTERNATE_GAP,
                time_limit=max(deadline.remaining(), 1e-4), should_stop=deadline.cancelled)
            self.offer_path(order, path_headings, solution.lower_bound)
            if headings is not None and not self.path[2] < before * (1.0 - _ALTERNATE_GAIN):
                return
            headings = np.empty(self.problem.n)
            headings[self.path[0]] = self.path[1]

    def solve(self, method, seed):
        """Plan with ``method``: directly where no search is needed, else by its routine."""
        if self.solve_direct(method):
            return
        reserve = self.final_reserve()
        if method == 'awism-ea' and self.initial is not None:
            self.solve_replan(seed, reserve)
        elif method == 'awism-ea' and self.alternates():
            self.solve_alternating(reserve)
        else:
            _ROUTINES[method](self, method, seed, reserve)

    def solve_direct(self, method) -> bool:
        """
        Solve a set that needs no search; return whether it was one.

        One location (length 0), a small set (every sequence, :meth:`solve_small`),
        every heading fixed (the ATSP) and a closed tour of at most 3 targets (one
        sequence up to reversal: IRIS alone).
        """
        problem = self.problem
        locations = problem.n + (problem.start is not None) + (problem.end_pose is not None)
        if locations == 1:
            # One target, no pose: a path of length 0 at any allowed heading.
            heading = [problem.intervals()[0, 0] % (2.0 * math.pi)]
            self.offer_result([0], heading, 0.0)
            self.stop_reason = self.final_reason = StopReason.EXACT
        elif problem.n <= 3 and self.vehicle or problem.n <= MAX_TARGETS and \
                method in EA_METHODS:
            self.solve_small()
        elif problem.fixed_headings:
            # An ATSP: neither a surrogate nor IRIS has anything to choose.
            self.construct()
            self.solve_atsp()
            # Every heading is given: the path's length is its lower bound.
            self.path = (*self.path[:3], self.path[2])
            if self.stop_reason == StopReason.DONE:
                self.search_reason = StopReason.DONE
        elif self.n <= 3:
            # One closed sequence (up to reversal, which keeps costs): IRIS alone.
            self.sequence = np.arange(self.n)
            self.headings = np.zeros(self.n)
            self.cost = tour_length(self.points, self.sequence, self.headings, self.r)
            self.stop_reason = self.final()
        else:
            return False
        return True

    def final_reserve(self) -> float:
        """Return the seconds kept for the final IRIS at the end of the budget."""
        growth = min(max((self.n - _IRIS_SMALL_N) / (_IRIS_LARGE_N - _IRIS_SMALL_N), 0.0), 1.0)
        share = _IRIS_SHARE + growth * (_IRIS_LARGE_SHARE - _IRIS_SHARE)
        return max(min(share * (self.deadline.end - self.deadline.start),
                       _IRIS_SECONDS_PER_TARGET * self.n),
                   _IRIS_MIN_SECONDS_PER_TARGET * self.n)

    def begin(self, method, reserve):
        """Start LKH where the method waits for it, and build the incumbent."""
        # A capped awism-ea run waits for LKH like mwism-ea: its result does not depend
        # on timing.
        wait = 'mwism-ea' if method == 'awism-ea' and self.counted() else method
        if wait in _LKH_WAIT_SHARE:
            # LKH runs in its child while the incumbent is built.
            self.start_lkh(self.deadline.share(_LKH_WAIT_SHARE[wait], reserve))
        if self.initial is None:
            self.construct()
        else:
            self.seed_incumbent()

    def finish(self, method):
        """Run the final IRIS after a search; the run's stop reason from both."""
        reason = self.final(unbounded=method in EA_METHODS and
                            self.params.limits.paper_timing)
        if self.stop_reason == StopReason.DONE:
            # No search ran (baseline, or awism-ea on a large set): the final IRIS's reason.
            self.stop_reason = reason
        elif reason == StopReason.CANCELLED:
            self.stop_reason = StopReason.CANCELLED

    def finish_descent(self):
        """Run the final IRIS after a search that ends by itself (replan, alternating)."""
        reason = self.final()
        if reason in (StopReason.CANCELLED, StopReason.TIME_LIMIT):
            self.stop_reason = reason

    # The methods' routines (see _ROUTINES), and awism-ea's two besides its search.

    def solve_replan(self, seed, reserve):
        """Improve an earlier tour (awism-ea) where the local search finds a gain."""
        self.seed_incumbent()
        self.memetic(seed, self.deadline.end - reserve)
        self.stop_reason = self.search_reason = StopReason.DONE
        self.finish_descent()

    def solve_alternating(self, reserve):
        """Plan constrained headings (awism-ea) by orders that know them, unlike the surrogate."""
        self.construct()
        self.alternate(self.deadline.end - reserve)
        if self.stop_reason == StopReason.DONE and self.deadline.cancelled():
            self.stop_reason = StopReason.CANCELLED
        self.search_reason = self.stop_reason
        self.finish_descent()

    def solve_ea(self, method, seed, reserve):
        """Run an EA method: the search (:meth:`evolve`), then the final IRIS."""
        self.begin(method, reserve)
        self.evolve(method, seed, reserve)
        self.finish(method)

    def solve_baseline(self, method, seed, reserve):
        """Plan C_r's denominator: IRIS on LKH's Euclidean tour (a shorter incumbent wins)."""
        self.begin(method, reserve)
        self.pick = self.lkh_tour(wait=True)
        self.finish(method)

    def solve_aa(self, method, seed, reserve):
        """Run the Alternating Algorithm on LKH's tour: its headings, reported as they are."""
        self.begin(method, reserve)
        sequence = self.lkh_tour(wait=True)
        if sequence is None:
            sequence = self.sequence
        headings = alternating_headings(self.points, sequence)
        self.sequence, self.headings = sequence, headings
        self.cost = tour_length(self.points, sequence, headings, self.r)
        self.lower_bound = math.nan
        self.search_reason = StopReason.DONE
        self.report_reference()

    def solve_sa(self, method, seed, reserve):
        """Run the sampling-based GTSP: its tour as it is; the incumbent if it fails."""
        self.begin(method, reserve)
        samples = self.params.samples
        try:
            result = sampled_tour(self.points, samples, self.r, deadline=self.deadline)
            failed = None
        except (ImportError, RuntimeError) as error:
            result, failed = None, error
        if failed is not None:
            if isinstance(failed, ImportError):
                warn_lkh_missing()
            self.warnings.append(f'LKH failed and was left out: {failed}; sa returns the '
                                 'incumbent')
            self.final()
        elif result is None:
            self.cut(f'sa with {samples} samples')
            self.search_reason = self.stop_reason
            # The incumbent is returned: the time left improves its headings.
            if not self.deadline.cancelled():
                self.final()
        else:
            self.sequence, self.headings, self.cost = result
            self.lower_bound = math.nan
            self.search_reason = StopReason.DONE
            self.report_reference()

    def report_reference(self):
        """Make the reference algorithms' own tour (aa, sa) the path, as they found it."""
        if self.vehicle:
            sequence, headings, cost = self.problem.embed(
                *self.targets_of(self.sequence, self.headings))
            self.path = (sequence, headings, cost, math.nan)

    def counted(self) -> bool:
        """Whether an EA cap bounds the run: then its phases do not depend on timing."""
        limits = self.params.limits
        return limits.max_generations is not None or limits.max_evaluations is not None

    def evolve(self, method, seed, reserve):
        """Run the search phase: the EA, offering the true length of its best now and then."""
        ea = self.params.ea
        max_generations = self.params.limits.max_generations
        max_evaluations = self.params.limits.max_evaluations
        paper_timing = self.params.limits.paper_timing
        evaluator, close_fitness = self._fitness(method)
        if self.deadline.cancelled():
            self.stop_reason = self.search_reason = StopReason.CANCELLED
            return
        ea_end = self.deadline.end if paper_timing else self.deadline.end - reserve
        improved = lkh = None
        if method == 'awism-ea':
            if self._lkh is not None:
                # A capped run: LKH's tour joins at the start, not when it arrives.
                lkh = self.lkh_tour(wait=True)
            # 2-opt on the surrogate from the incumbent: a local optimum in a fraction
            # of a second where the EA from permutations would need minutes.  Before the
            # EA it takes a share of the search; where it is the search, of the budget.
            self.report('search')
            large = self.n >= _IRIS_LARGE_N and not self.counted()
            improved = self.sequence if evaluator is None else surrogate_two_opt(
                evaluator['surrogate'], self.sequence,
                self.deadline.share(_TWO_OPT_SHARE, 0.0 if large else reserve))
            if large:
                # At this size the EA barely moves in seconds while IRIS still shortens
                # the tour by percents: the local search on true lengths and the final
                # IRIS get the rest of the budget.
                self.pick = improved
                # Its descent seldom finishes in such budgets: the final IRIS keeps its time.
                self.memetic(seed, ea_end, borrow=False)
                return
        per_target = _EA_SETUP_SECONDS_PER_TARGET if method in SURROGATE_METHODS else \
            _EXACT_SETUP_SECONDS_PER_TARGET
        setup = self.n * (per_target + _EA_SETUP_SECONDS_PER_GENE * ea.population_size)
        if self.deadline.until(ea_end).remaining() < setup:
            # Not even one evaluated population fits: the incumbent goes to the final IRIS.
            if method in ('iwism-ea', 'mwism-ea'):
                self.lkh_tour(wait=True)
            self.cut('the search')
            return
        seeds = np.random.SeedSequence(seed).spawn(2)
        if method == 'iwism-ea':
            tour = self.lkh_tour(wait=True)
            population = np.tile(self.sequence if tour is None else tour,
                                 (ea.population_size, 1))
        else:
            population = random_population(self.n, ea.population_size,
                                           np.random.default_rng(seeds[0]))
            if method == 'mwism-ea':
                tour = self.lkh_tour(wait=True)
                population[0] = self.sequence if tour is None else tour
            elif method == 'awism-ea':
                population[0] = improved
                population[-1] = self.sequence
                if lkh is not None and ea.population_size > 2:
                    population[-2] = lkh
        timed = not self.counted()
        search_end = ea_end
        if method == 'awism-ea' and not paper_timing:
            # The EA explores; the local search on true lengths takes its share of the
            # rest.  A minimum for the EA lost to the local search wherever it held (side
            # by side, mean C_r d = 1 / 10: n = 500 at 1 s 0.505 / 0.368 with 2 ms per
            # target, 0.489 / 0.303 with 0.5 ms; in another pair 0.495 / 0.326 with 0.5 ms,
            # 0.488 / 0.302 with none; n = 1000 at 2 s 0.505 / 0.375, 0.492 / 0.305).
            now = time.perf_counter()
            ea_end = now + (1.0 - self.params.memetic.local_search_share) * \
                max(search_end - now, 0.0)
        if method == 'awism-ea' and timed and \
                self.deadline.until(ea_end).remaining() >= _LKH_SECONDS_PER_TARGET * self.n:
            self.start_lkh(self.deadline.until(ea_end))
        best = {'sequence': None, 'measured': None, 'next': 0.0}

        def on_progress(event):
            self.estimate = event.best_estimate
            self.generations, self.evaluations = event.generation, event.evaluations
            best['sequence'] = event.sequence
            self.report('search')

        helper = None
        if method == 'awism-ea' and timed and not paper_timing:
            helper = self.background_search(self.sequence, self.headings, ea_end,
                                            np.random.SeedSequence(seed).spawn(4)[3],
                                            self.cost)

        def between_chunks():
            # Runs between EA chunks: LKH's tour when it arrives (it joins the
            # population), the background search's (for the incumbent only: with e elite
            # copies it would take the EA's population over), and now and then the true
            # length of the EA's best (quick IRIS headings) for the incumbent.
            self.take_background(helper)
            if self._lkh is not None:
                tour = self.lkh_tour(wait=False)
                if tour is not None:
                    return tour
            now = time.perf_counter()
            candidate = best['sequence']
            if timed and candidate is not None and now >= best['next'] and \
                    not np.array_equal(candidate, best['measured']):
                best['measured'] = candidate
                if self.quick_headings(candidate, share=_TRUE_LENGTH_SHARE) and \
                        helper is not None:
                    helper.post(self.sequence, self.headings, self.cost)
                spent = time.perf_counter() - now
                best['next'] = time.perf_counter() + max(
                    _TRUE_LENGTH_PERIOD, spent * (1.0 - _TRUE_LENGTH_SHARE) / _TRUE_LENGTH_SHARE)
                self.report('search')
            return None

        try:
            result = evolve(population, ea, seed=seeds[1],
                            deadline=self.deadline.until(ea_end).end,
                            max_generations=max_generations, max_evaluations=max_evaluations,
                            should_stop=self.deadline.cancelled, on_progress=on_progress,
                            inject=between_chunks, **evaluator)
        finally:
            close_fitness()
            if helper is not None:
                helper.close()
        self.take_background(helper)
        self.close()
        self.estimate, self.generations, self.evaluations = \
            result.estimate, result.generations, result.evaluations
        self.stop_reason = self.search_reason = result.stop_reason
        if result.stop_reason != StopReason.CANCELLED or not self.cancelled_by_caller:
            # The EA's best goes to the final IRIS only if its own fitness ranks it
            # ahead of the incumbent (a random start may not have got there in time).
            if 'surrogate' in evaluator:
                incumbent = evaluator['surrogate'].tour_estimate(self.sequence)
            elif self.deadline.remaining() >= _EXACT_SETUP_SECONDS_PER_TARGET * self.n:
                incumbent = evaluator['evaluate_many'](self.sequence[None])[0]
            else:
                incumbent = math.inf
            if result.estimate < incumbent:
                self.pick = result.sequence
                if method == 'awism-ea':
                    # The EA's best is seldom a 2-opt optimum of its own fitness.
                    self.pick = surrogate_two_opt(evaluator['surrogate'], result.sequence,
                                                  self.deadline.share(_TWO_OPT_SHARE, reserve))
            if method == 'awism-ea' and not paper_timing:
                self.memetic(seed, search_end)

    def background_search(self, sequence, headings, end, seed, cost=None):
        """
        Start rounds of the local search from the tour on a second core until ``end``.

        None unless ``threads`` is 2; the caller closes it.  ``cost``: the tour's true
        length, if known.
        """
        if self.params.memetic.threads < 2:
            return None
        if cost is None:
            cost = tour_length(self.points, sequence, headings, self.r)
        return BackgroundSearch(self.points, self.r, sequence, headings, cost, end, seed,
                                _MEMETIC_ROUND_SECONDS, fixed=self.depot,
                                heading_intervals=self.proxy_intervals)

    def take_background(self, helper):
        """Offer the background search's newest tour (if any) to the incumbent."""
        tour = None if helper is None else helper.take()
        if tour is not None:
            self.offer(*tour)

    def memetic(self, seed, end, borrow=True):
        """
        Improve the search's pick on true lengths until ``end`` (awism-ea).

        Rounds alternate IRIS (global headings for the sequence, from its own) and
        the local search from there, on the pick (the EA's best; else the incumbent)
        and then on each round's result; every tour is offered to the incumbent, which
        becomes the final IRIS's pick once a descent finished.  With ``borrow`` the first
        descent (and its IRIS) may go on into the final IRIS's reserve, up to
        _DESCENT_BORROW of it.  A capped run (its result must not depend on timing) has
        one round without kicks and an untimed IRIS.
        """
        deadline = self.deadline.until(end)
        if self.params.memetic.local_search_share <= 0.0 or deadline.expired():
            return
        self.report('memetic')
        if self.pick is None:
            sequence, headings = self.sequence, self.headings
        else:
            sequence, headings = self.pick, self.inherited_headings(self.pick)
        rng = np.random.default_rng(np.random.SeedSequence(seed).spawn(3)[2])
        counted = self.counted()
        descended = False
        # With two threads, a second trajectory from the same tour on the other core: the
        # incumbent takes the shorter of the two.
        helper = None if counted else self.background_search(
            sequence, headings, deadline.end, np.random.SeedSequence(seed).spawn(5)[4])
        # With ``borrow``, the first descent may finish in part of the final IRIS's time:
        # a half-done one is no pick (below), and from its headings a cut final IRIS
        # still has a tour.
        descent = None if counted or not borrow else self.deadline.until(
            deadline.end + _DESCENT_BORROW * max(self.deadline.end - deadline.end, 0.0))
        try:
            while not deadline.expired():
                rounds = deadline if counted else next_round(deadline, _MEMETIC_ROUND_SECONDS)
                solution, result = search_round(self.points, sequence, headings, self.r,
                                                rounds, rng, timed=not counted,
                                                fixed=self.depot,
                                                heading_intervals=self.proxy_intervals,
                                                descent_deadline=None if descended else
                                                descent)
                self.offer(sequence, solution.headings, solution.lower_bound)
                self.offer(result.sequence, result.headings)
                sequence, headings = result.sequence, result.headings
                descended = descended or result.local_optimum
                if counted:
                    break
        finally:
            if helper is not None:
                helper.close()
        self.take_background(helper)
        if descended:
            # A half-done descent is no better a pick than the EA's once the final IRIS
            # re-heads both (n = 2000, 10 s: C_r 0.635 from it, 0.50 from the EA's pick);
            # its shorter tour still stands as the incumbent.
            self.pick = self.sequence

    def _fitness(self, method):
        """
        Return the EA's fitness and a function that ends its threads.

        The fitness is the surrogate (the fast path) or an exact evaluation of batches
        of sequences, shared by ``fitness_threads`` threads.  None for awism-ea on a set
        too large for the surrogate's window keys (it plans without the EA there).
        """
        fitness = self.params.fitness
        if method in SURROGATE_METHODS:
            model = fitness.model
            if not isinstance(model, SurrogateModel):
                model = load_model(model)
            if method == 'awism-ea' and self.n >= _IRIS_LARGE_N and not self.counted() and \
                    not keys_fit(self.n, model.window_size):
                return None, lambda: None
            return {'surrogate': TourEstimator(self.points, model, turning_radius=self.r,
                                               cache_size=fitness.cache_size),
                    'scale': self.r}, lambda: None
        if method == 'wiris-ea':
            wiris = WindowedIris(self.points, turning_radius=self.r, k_max=fitness.fitness_k_max,
                                 threads=fitness.fitness_threads)
            return {'evaluate_many': wiris.tour_estimates,
                    'min_batch': fitness.fitness_threads}, wiris.close
        points, r = self.points, self.r
        team = ThreadTeam(fitness.fitness_threads)

        def evaluate_many(sequences):
            costs = np.empty(len(sequences))

            def work(start, stop):
                for row in range(start, stop):
                    costs[row] = solve_dtp(points, sequences[row], turning_radius=r,
                                           k_max=fitness.fitness_k_max, gap_tolerance=0.0).cost

            team.run(work, len(sequences))
            return costs

        return {'evaluate_many': evaluate_many, 'min_batch': fitness.fitness_threads}, \
            team.close


# Each method's routine: its own home, over the shared phases above.
_ROUTINES = {**dict.fromkeys(EA_METHODS, Run.solve_ea), 'baseline': Run.solve_baseline,
             'aa': Run.solve_aa, 'sa': Run.solve_sa}
