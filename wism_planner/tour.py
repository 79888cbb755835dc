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


"""The result of a plan, :class:`Tour`, and the reports on the way, :class:`PlanProgress`."""

from dataclasses import dataclass, field
import math

import numpy as np

from .budget import StopReason
from .problem import Problem


@dataclass(frozen=True)
class Tour:
    """
    A planned Dubins path through all targets: a closed tour, or the vehicle's path.

    ``sequence`` lists input indices in visiting order (a closed tour without a start
    pose starts at 0); ``headings[i]`` (rad, [0, 2pi)) is the heading at
    ``points[sequence[i]]``, inside its heading interval.  ``start`` (a pose or None),
    ``end`` (``'closed'``, ``'open'`` or a pose) and ``heading_intervals`` are the
    problem's (:mod:`~wism_planner.problem`).  ``cost`` is the length in metres of
    the whole path, the legs from the start pose and to the end pose included, and
    ``lower_bound`` a proven lower bound on the best path for this
    sequence (NaN where the method gives none); ``estimate`` is the best surrogate
    (or fitness) value of the EA, NaN for the other methods.  Duplicated targets are
    visited together; ``merged`` lists (duplicate, kept) index pairs; ``history`` the
    (elapsed s, true length m) of every new incumbent, lengths falling.  ``warnings``
    names the phases the budget cut short.  Stop reasons are
    :class:`~wism_planner.budget.StopReason` values (``str``): ``search_stop_reason``
    is the search's (the EA's ``GENERATIONS``, ``EVALUATIONS``, ``TIME_LIMIT`` or
    ``CANCELLED``; ``DONE`` for ``'aa'`` and ``'sa'``; None without a search),
    ``final_stop_reason`` the final IRIS's (``GAP``, ``K_MAX``, ``TIME_LIMIT``,
    ``CANCELLED``; None without one) and ``stop_reason`` the run's: ``CANCELLED`` or
    ``TIME_LIMIT`` if either cut it, else the search's, else the final IRIS's, and
    ``EXACT`` for one target.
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
    stop_reason: StopReason
    parameters: dict = field(default_factory=dict)
    merged: tuple = ()
    warnings: tuple = ()
    search_stop_reason: StopReason | None = None
    final_stop_reason: StopReason | None = None
    history: tuple = ()
    start: tuple | None = None
    end: object = 'closed'
    heading_intervals: np.ndarray | None = None
    altitudes: np.ndarray | None = None

    def problem(self) -> Problem:
        """Return the problem this tour solves (every input target)."""
        return Problem(self.points, self.turning_radius, self.start, self.end,
                       self.heading_intervals, self.altitudes)

    def sample(self, step: float) -> np.ndarray:
        """
        Poses (x, y, yaw) every ``step`` metres along the path.

        The first row is the start pose (else the first target), the last the end pose,
        the last target (``'open'``) or the first row again (``'closed'``); every
        target and pose is a row, exactly (``step`` inf: nothing else).
        Yaw is wrapped to [-pi, pi) (``headings`` keep [0, 2 pi)).  With altitudes (targets
        given with a z column, or poses with a z) a fourth column holds z, linear in arc
        length between consecutive locations.
        """
        step = float(step)
        if not step > 0.0:
            raise ValueError(f'step must be a positive number of metres; got {step!r}')
        if not math.isfinite(step):
            # The targets alone (and the first again), as path_step's inf asks.
            step = 2.0 * max(self.cost, 1.0)
        return self.problem().sample(self.sequence, self.headings, step)

    def path_step(self, step: float, max_poses: int) -> float:
        """
        Return the sampling step (m) for at most ``max_poses`` poses, ``step`` if it fits.

        Each leg gives at most ceil(length / step) + 1 poses.  Returns inf when the
        targets alone exceed ``max_poses`` (then ``sample(inf)`` gives just them).
        """
        legs = len(self.sequence) + 2
        needed = self.cost / step + 2 * legs
        if needed <= max_poses:
            return step
        room = max_poses - 2 * legs
        return self.cost / room if room > 0 else math.inf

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
            'targets': self.points.tolist(),
            'sequence': self.sequence.tolist(), 'headings': self.headings.tolist(),
            'cost': self.cost, 'lower_bound': number(self.lower_bound),
            'gap': number(self.gap), 'estimate': number(self.estimate),
            'elapsed': self.elapsed, 'method': self.method,
            'turning_radius': self.turning_radius, 'time_limit': self.time_limit,
            'generations': self.generations, 'evaluations': self.evaluations,
            'stop_reason': self.stop_reason, 'search_stop_reason': self.search_stop_reason,
            'final_stop_reason': self.final_stop_reason,
            'parameters': {k: v for k, v in self.parameters.items()
                           if isinstance(v, (int, float, str, bool, type(None)))},
            'merged': [list(pair) for pair in self.merged],
            'warnings': list(self.warnings),
            'history': [list(step) for step in self.history],
            'start': None if self.start is None else list(self.start),
            'end': self.end if isinstance(self.end, str) else list(self.end),
            'heading_intervals': None if self.heading_intervals is None else
            self.heading_intervals.tolist(),
            'altitudes': None if self.altitudes is None else self.altitudes.tolist(),
        }
        if step is not None:
            record['path'] = self.sample(step).tolist()
        return record


@dataclass(frozen=True)
class PlanProgress:
    """
    A progress report of :func:`plan_tour`.

    ``best_cost`` is the true length (m) of the best tour held so far (the
    incumbent; non-increasing, inf before the first), ``best_estimate`` the EA's best
    surrogate estimate (m; NaN outside the EA), ``phase`` one of
    :data:`~wism_planner.parameters.PHASES`.
    ``tick`` is False for a report of something new (a shorter tour, a better
    estimate, a phase starting) and True for a heartbeat: at most every
    :data:`TICK_SECONDS` while nothing changes, so a progress bar never freezes.
    """

    elapsed: float
    phase: str
    best_cost: float
    best_estimate: float
    generation: int
    evaluations: int
    tick: bool = False


#: Seconds between heartbeat reports (``PlanProgress.tick``) while nothing improves.
TICK_SECONDS = 0.1
