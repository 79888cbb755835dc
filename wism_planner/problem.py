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
The planning problem: targets, turning radius, the vehicle's start pose, the end, headings.

One immutable, validated description that the planner's layers read.  A plan visits the
targets in a ``sequence`` with a heading at each; the *path* it describes is the chain
of locations

    [start pose] -> targets in sequence order -> [end pose]

closed (back to the first location: the start pose with its heading, else the first
target) when ``end`` is ``'closed'``, open otherwise (``'open'`` ends at the last target
with any heading, a pose ends there).  The start and end poses are locations with a
fixed heading (an interval of width 0); each target may carry an interval of allowed
headings.  Without a start pose, a closed path is today's tour and an open one a
Hamiltonian path that may begin at any target.
"""

from dataclasses import dataclass
import math

import numpy as np

from .dtp import clamp_headings, free_intervals, solve_dtp, tour_poses
from .dubins import check_turning_radius, dubins_lengths, TWO_PI
from .kernel_cache import runnable
from .validation import check_heading_intervals, check_points, check_pose

#: The end modes besides an end pose (x, y, heading).
END_MODES = ('closed', 'open')

# Pairs of targets per block of :meth:`Problem.leg_weights` (the deadline is checked between).
_WEIGHT_PAIRS = 250_000


def tolerance_intervals(headings, tolerance: float) -> np.ndarray:
    """Return the (n, 2) heading intervals ``headings`` +- ``tolerance`` (rad) as (low, width)."""
    headings = np.asarray(headings, dtype=np.float64)
    return np.column_stack([headings - tolerance, np.full(len(headings), 2.0 * tolerance)])


def check_end(end):
    """Return ``end`` as ``'closed'``, ``'open'`` or a pose tuple; ValueError naming ``end``."""
    if isinstance(end, str):
        if end not in END_MODES:
            raise ValueError(f"end must be 'closed', 'open' or a pose (x, y, heading); got "
                             f'{end!r}')
        return end
    return check_pose(end, 'end')


@dataclass(frozen=True, eq=False)
class Problem:
    """
    A validated planning problem (see the module docstring for the path it describes).

    ``points`` (n, 2) target positions in metres, or (n, 3) with their altitudes z;
    ``turning_radius`` in metres; ``start`` None or the vehicle's pose (x, y, heading
    in rad, optionally z); ``end`` ``'closed'``, ``'open'`` or a pose;
    ``heading_intervals`` None (every heading free) or (n, 2) rows (low, width) in
    radians, counter-clockwise from low (width 0: fixed, 2 pi: free).  The plan is
    planar; altitudes only ride along (:meth:`sample`).  The arrays are read-only
    copies: ``points`` (n, 2) and ``altitudes`` (n,) or None.
    """

    points: np.ndarray
    turning_radius: float = 1.0
    start: tuple | None = None
    end: object = 'closed'
    heading_intervals: np.ndarray | None = None
    altitudes: np.ndarray | None = None

    def __post_init__(self):
        points = check_points(self.points, altitudes=True).copy()
        altitudes = self.altitudes
        if points.shape[1] == 3:
            points, altitudes = points[:, :2].copy(), points[:, 2].copy()
        elif altitudes is not None:
            altitudes = np.array(altitudes, dtype=np.float64)
            if altitudes.shape != (len(points),) or not np.all(np.isfinite(altitudes)):
                raise ValueError(f'altitudes must hold {len(points)} finite values; got '
                                 f'shape {altitudes.shape}')
        for array in (points, altitudes):
            if array is not None:
                array.flags.writeable = False
        object.__setattr__(self, 'points', points)
        object.__setattr__(self, 'altitudes', altitudes)
        object.__setattr__(self, 'turning_radius', check_turning_radius(self.turning_radius))
        if self.start is not None:
            object.__setattr__(self, 'start', check_pose(self.start, 'start'))
        object.__setattr__(self, 'end', check_end(self.end))
        if self.heading_intervals is not None:
            intervals = check_heading_intervals(self.heading_intervals, len(points))
            if np.all(intervals[:, 1] >= TWO_PI):
                intervals = None
            else:
                intervals.flags.writeable = False
            object.__setattr__(self, 'heading_intervals', intervals)

    @property
    def n(self) -> int:
        """Return the number of targets."""
        return self.points.shape[0]

    @property
    def closed(self) -> bool:
        """Whether the path returns to its first location."""
        return isinstance(self.end, str) and self.end == 'closed'

    @property
    def end_pose(self) -> tuple | None:
        """Return the pose the path must end at, or None."""
        return None if isinstance(self.end, str) else self.end

    @property
    def plain(self) -> bool:
        """Whether this is the paper's problem: a closed tour, no poses, free headings."""
        return self.closed and self.start is None and self.heading_intervals is None

    @property
    def fixed_headings(self) -> bool:
        """Return whether every target's heading is fixed (then the problem is an ATSP)."""
        return self.heading_intervals is not None and bool(
            np.all(self.heading_intervals[:, 1] <= 0.0))

    def intervals(self) -> np.ndarray:
        """Return the (n, 2) heading intervals, free ones included."""
        if self.heading_intervals is None:
            return runnable(free_intervals)(self.n)
        return self.heading_intervals.copy()

    def subset(self, keep) -> 'Problem':
        """Return the problem over the targets ``keep`` (indices), same poses and end."""
        intervals = None if self.heading_intervals is None else self.heading_intervals[keep]
        altitudes = None if self.altitudes is None else self.altitudes[keep]
        return Problem(self.points[keep], self.turning_radius, self.start, self.end, intervals,
                       altitudes)

    # The path.

    def chain(self, sequence, headings=None):
        """
        Return the path's locations for ``sequence``: (points, intervals, headings, first).

        ``points`` (m, 2) and ``intervals`` (m, 2) in path order, the poses included;
        ``headings`` (m,) the poses' headings and ``headings`` (target headings in
        sequence order) between them, or None; ``first`` the index of the first target.
        """
        sequence = np.asarray(sequence, dtype=np.int64)
        points = [self.points[sequence]]
        intervals = [self.intervals()[sequence]]
        first = 0
        if self.start is not None:
            points.insert(0, np.array([self.start[:2]]))
            intervals.insert(0, np.array([[self.start[2] % TWO_PI, 0.0]]))
            first = 1
        end = self.end_pose
        if end is not None:
            points.append(np.array([end[:2]]))
            intervals.append(np.array([[end[2] % TWO_PI, 0.0]]))
        chain_headings = None
        if headings is not None:
            parts = [np.asarray(headings, dtype=np.float64)]
            if self.start is not None:
                parts.insert(0, np.array([self.start[2]]))
            if end is not None:
                parts.append(np.array([end[2]]))
            chain_headings = np.mod(np.concatenate(parts), TWO_PI)
        return (np.ascontiguousarray(np.vstack(points)),
                np.ascontiguousarray(np.vstack(intervals)), chain_headings, first)

    def path_length(self, sequence, headings) -> float:
        """Return the length (m) of the path through ``sequence`` with ``headings``."""
        points, _, chain_headings, _ = self.chain(sequence, headings)
        states = np.column_stack([points, chain_headings])
        ends = np.roll(states, -1, axis=0)
        if not self.closed:
            states, ends = states[:-1], ends[:-1]
        return float(dubins_lengths(states, ends, self.turning_radius).sum())

    def clamp(self, sequence, headings) -> np.ndarray:
        """Return ``headings`` (sequence order) moved into their intervals (nearer bound)."""
        if self.heading_intervals is None:
            return np.mod(np.asarray(headings, dtype=np.float64), TWO_PI)
        bounds = self.heading_intervals[np.asarray(sequence)]
        # A copy: a read-only array (a Tour's) would be another signature of the kernel.
        return runnable(clamp_headings)(np.array(headings, dtype=np.float64),
                                        np.ascontiguousarray(bounds))

    def embed(self, sequence, headings):
        """
        Return the best path from a cyclic order: (sequence, headings, length in m).

        Tries both directions of the cycle (reversed, every heading turns by pi) and,
        unless the path is a closed tour without a start pose, every cut: the path
        starts at one target of the cycle and ends at its predecessor.  Headings are
        moved into their intervals.
        """
        sequence = np.asarray(sequence, dtype=np.int64)
        headings = np.asarray(headings, dtype=np.float64)
        if self.closed and self.start is None:
            headings = self.clamp(sequence, headings)
            return sequence, headings, self.path_length(sequence, headings)
        best = None
        for seq, heads in ((sequence, headings),
                           (sequence[::-1], np.mod(headings[::-1] + math.pi, TWO_PI))):
            heads = self.clamp(seq, heads)
            cost, cut = self._best_cut(seq, heads)
            if best is None or cost < best[2]:
                best = (np.roll(seq, -cut), np.roll(heads, -cut), cost)
        return best

    def _best_cut(self, sequence, headings):
        """Return (length, cut) of the shortest path that starts at ``sequence[cut]``."""
        r = self.turning_radius
        states = np.column_stack([self.points[sequence], headings])
        previous = np.roll(states, 1, axis=0)
        # Leg into position i from position i - 1 (the leg a cut at i drops).
        legs = dubins_lengths(previous, states, r)
        cost = legs.sum() - legs
        if self.start is not None:
            start = np.tile(self.start[:3], (len(states), 1))
            cost += dubins_lengths(start, states, r)
        tail = self.start if self.closed else self.end_pose
        if tail is not None:
            # The path leaves the target before the cut for the start or end pose.
            cost += dubins_lengths(previous, np.tile(tail[:3], (len(states), 1)), r)
        cut = int(np.argmin(cost))
        return float(cost[cut]), cut

    @property
    def depot(self) -> bool:
        """Whether :meth:`leg_weights` adds a depot: the path has poses or an open end."""
        return not self.closed or self.start is not None

    def leg_weights(self, headings=None, deadline=None) -> np.ndarray | None:
        """
        Return the asymmetric matrix (m) of the path's legs between targets, for an ATSP.

        Entry [i, j] is the Dubins length from target i to target j: with ``headings``
        (n,) (one per target) at those; without, each leg at the chord direction
        moved into both ends' intervals (a free target's leg is then the straight
        line).  With :attr:`depot` one more city, n, stands for the poses: leaving it
        costs the leg from the start pose (0 without one), entering it the leg to the
        start pose (closed), to the end pose, or 0 (open); a tour through the cities
        is then the path that starts after the depot.  None once ``deadline`` expired.
        """
        n, r = self.n, self.turning_radius
        points, bounds = self.points, self.intervals()
        if headings is not None:
            headings = np.mod(np.asarray(headings, dtype=np.float64), TWO_PI)

        def legs(tails, tail_bounds, heads, head_bounds, tail_headings, head_headings):
            # The Dubins lengths tails[k] -> heads[k]; poses (bounds None) keep their heading.
            if tail_headings is None or head_headings is None:
                chord = np.arctan2(heads[:, 1] - tails[:, 1], heads[:, 0] - tails[:, 0])
            if tail_headings is None:
                tail_headings = clamp_headings(chord, np.ascontiguousarray(tail_bounds))
            if head_headings is None:
                head_headings = clamp_headings(chord.copy(), np.ascontiguousarray(head_bounds))
            return dubins_lengths(np.column_stack([tails, tail_headings]),
                                  np.column_stack([heads, head_headings]), r)

        size = n + self.depot
        weights = np.zeros((size, size))
        columns = np.arange(n)
        rows = max(1, _WEIGHT_PAIRS // n)
        for first in range(0, n, rows):
            if deadline is not None and deadline.expired():
                return None
            last = min(first + rows, n)
            tail = np.repeat(np.arange(first, last), n)
            head = np.tile(columns, last - first)
            weights[first:last, :n] = legs(
                points[tail], bounds[tail], points[head], bounds[head],
                None if headings is None else headings[tail],
                None if headings is None else headings[head]).reshape(-1, n)
        np.fill_diagonal(weights, 0.0)
        if self.start is not None:
            weights[n, :n] = legs(np.tile(self.start[:2], (n, 1)), None, points, bounds,
                                  np.full(n, self.start[2]), headings)
        tail_pose = self.start if self.closed else self.end_pose
        if tail_pose is not None:
            weights[:n, n] = legs(points, bounds, np.tile(tail_pose[:2], (n, 1)), None,
                                  headings, np.full(n, tail_pose[2]))
        return weights

    def solve_headings(self, sequence, headings=None, **iris):
        """
        Return IRIS on the path of ``sequence``: (headings in sequence order, solution).

        ``headings`` (sequence order) start it; ``iris`` are :func:`solve_dtp`'s
        keywords (k_max, gap_tolerance, time_limit, should_stop).  The solution's cost
        and lower bound are the whole path's.
        """
        points, intervals, chain_headings, first = self.chain(sequence, headings)
        solution = solve_dtp(points, np.arange(len(points)), turning_radius=self.turning_radius,
                             closed=self.closed, heading_intervals=intervals,
                             initial_headings=chain_headings, **iris)
        return np.asarray(solution.headings[first:first + self.n]), solution

    @property
    def has_altitudes(self) -> bool:
        """Return whether the targets or the poses carry a z."""
        return self.altitudes is not None or any(
            pose is not None and len(pose) == 4 for pose in (self.start, self.end_pose))

    def sample(self, sequence, headings, step: float) -> np.ndarray:
        """
        Poses (x, y, heading) every ``step`` metres along the path, through every location.

        With altitudes (:attr:`has_altitudes`) a fourth column holds z, linear in arc
        length along each leg; a pose without z takes its neighbouring target's (0
        without target altitudes).
        """
        points, _, chain_headings, first = self.chain(sequence, headings)
        heights = None
        if self.has_altitudes:
            targets = np.zeros(self.n) if self.altitudes is None else self.altitudes
            targets = targets[np.asarray(sequence, dtype=np.int64)]
            heights = [targets]
            if self.start is not None:
                heights.insert(0, [self.start[3] if len(self.start) == 4 else targets[0]])
            end = self.end_pose
            if end is not None:
                heights.append([end[3] if len(end) == 4 else targets[-1]])
            heights = np.concatenate(heights)
        return tour_poses(points, np.arange(len(points)), chain_headings, self.turning_radius,
                          step, closed=self.closed, altitudes=heights)
