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
A proven lower bound on every closed Dubins tour through a set of points.

Each target's heading circle is split into intervals; a *node* is a (target, interval)
pair and the cost of the arc from node u to node w is the DIP length
(:mod:`~wism_planner.intervals`): no Dubins path from u's point, leaving with a heading
in u's interval, reaches w's point arriving in w's interval any shorter.  A closed tour
visits every target once at some heading, inside one interval of it, so its length is at
least the cost of the generalized TSP tour through those nodes (Manyam & Rathinam, "On
tightly bounding the Dubins traveling salesman's optimum", arXiv:1506.08752).  That
GTSP's linear relaxation is solved here, with x_e >= 0 per arc:

- flow conservation at every node (in-flow = out-flow),
- one visit per target (the out-flow of its nodes sums to 1),
- subtour elimination over sets S of targets (the flow leaving S is at least 1),
  separated by a global minimum cut of the target-level flow;

arcs are priced in (column generation), and the intervals that carry flow are halved
while the budget lasts (finer intervals only raise DIP costs, so the relaxation's value
never falls).  The value reported is never the LP's primal objective: it is the
Lagrangian bound of the duals y of the last solve over *every* arc,

    L(y) = sum of the visit duals + sum of the cut duals (clipped at 0)
           + sum over all arcs e of min(0, reduced cost of e),

valid for any y because every tour has x_e in {0, 1}; arcs not in the LP yet, dual
values off by the solver's tolerances and unconverged solves only lower it.  A relative
1e-9 of its terms is subtracted against floating-point rounding.
"""

from dataclasses import dataclass
import math
import time

import numba as nb
import numpy as np

from .budget import Deadline, StopReason
from .dubins import check_turning_radius, TWO_PI
from .ea import check_seed
from .etsp import euclidean_tour
from .intervals import dip_kernel
from .validation import check_points, check_positive_number

#: The method name of :attr:`LowerBound.method`.
METHOD = 'gtsp-lp'
# Intervals per target at the first level, and the most nodes (target, interval) of a
# level: the arc matrices are (nodes x nodes) float64, two of them (72 MB each here).
_FIRST_INTERVALS = 4
MAX_NODES = 3000
# An interval is halved when at least this much flow passes its node.
_USED_FLOW = 1e-9
# Arcs priced in per round, per node of the level (the most negative reduced costs).
_PRICED_PER_NODE = 2
# A cut is added when the minimum cut of the target-level flow (both directions) is
# below 2 by more than this.
_CUT_TOLERANCE = 1e-6
# Relative safety margin subtracted from the Lagrangian bound (floating point).
_ROUNDING = 1e-9


@dataclass(frozen=True)
class LowerBound:
    """
    A lower bound (m) on the length of every closed Dubins tour through the points.

    ``method`` names the relaxation (:data:`METHOD`), ``levels`` the refinement levels
    solved, ``nodes`` the (target, interval) pairs of the last of them and
    ``finest`` its narrowest interval (rad); ``stop_reason`` is ``TIME_LIMIT``,
    ``CANCELLED``, ``K_MAX`` (:data:`MAX_NODES` reached) or ``EXACT`` (one target).
    """

    value: float
    method: str
    levels: int
    nodes: int
    finest: float
    stop_reason: StopReason
    elapsed: float

    def gap(self, cost: float) -> float:
        """Return how much longer than optimal a tour of ``cost`` m can be (0.05: 5 %)."""
        if self.value <= 0.0:
            return math.inf if cost > 0.0 else 0.0
        return max(cost / self.value - 1.0, 0.0)


@nb.njit(cache=True, nogil=True, error_model='numpy')
def _arc_costs(xs, ys, lows, widths, owner, previous, old):
    """
    Return the DIP cost of every arc between nodes (inf within a target).

    A node whose interval did not change (``previous[u] >= 0``, its row in ``old``)
    keeps its costs to the other unchanged nodes.
    """
    count = xs.shape[0]
    costs = np.empty((count, count))
    for u in range(count):
        for w in range(count):
            if owner[u] == owner[w]:
                costs[u, w] = np.inf
            elif previous[u] >= 0 and previous[w] >= 0:
                costs[u, w] = old[previous[u], previous[w]]
            else:
                costs[u, w] = dip_kernel(xs[u], ys[u], lows[u], widths[u],
                                         xs[w], ys[w], lows[w], widths[w])[0]
    return costs


@nb.njit(cache=True, nogil=True, error_model='numpy')
def _min_cut(weights):
    """
    Return (value, side) of a global minimum cut of symmetric ``weights`` (Stoer-Wagner).

    ``side`` marks the targets on one side of the cut.
    """
    n = weights.shape[0]
    w = weights.copy()
    group = np.arange(n)
    alive = np.ones(n, dtype=np.bool_)
    best = np.inf
    side = np.zeros(n, dtype=np.bool_)
    for phase in range(n - 1):
        added = np.zeros(n, dtype=np.bool_)
        link = np.zeros(n)
        previous = last = -1
        for step in range(n - phase):
            pick = -1
            for v in range(n):
                if alive[v] and not added[v] and (pick < 0 or link[v] > link[pick]):
                    pick = v
            added[pick] = True
            previous, last = last, pick
            for v in range(n):
                if alive[v]:
                    link[v] += w[pick, v]
        cut = 0.0
        for v in range(n):
            if alive[v] and v != last:
                cut += w[last, v]
        if cut < best:
            best = cut
            for v in range(n):
                side[v] = group[v] == last
        # Merge last into previous.
        for v in range(n):
            if group[v] == last:
                group[v] = previous
            w[previous, v] += w[last, v]
            w[v, previous] += w[v, last]
        w[previous, previous] = 0.0
        alive[last] = False
    return best, side


class _Level:
    """
    The LP of one refinement level: nodes, arc costs, the columns in the LP, its cuts.

    ``previous`` and ``old_costs``: each node's row in the last level's arc costs (-1
    for a new interval) and those costs, which unchanged pairs of nodes keep.
    """

    def __init__(self, highspy, points, intervals, cuts, previous, old_costs):
        self.highspy = highspy
        self.n = len(intervals)
        self.owner = np.repeat(np.arange(self.n), [len(rows) for rows in intervals])
        self.first = np.concatenate([[0], np.cumsum([len(rows) for rows in intervals])])
        self.lows = np.array([low for rows in intervals for low, _ in rows])
        self.widths = np.array([width for rows in intervals for _, width in rows])
        self.costs = _arc_costs(points[self.owner, 0], points[self.owner, 1], self.lows,
                                self.widths, self.owner, previous, old_costs)
        self.count = len(self.owner)
        self.cuts = []
        self.tails = np.zeros(0, dtype=np.int64)
        self.heads = np.zeros(0, dtype=np.int64)
        self.active = np.zeros((self.count, self.count), dtype=np.bool_)
        lp = highspy.Highs()
        lp.setOptionValue('output_flag', False)
        self.deadline = None
        lp.cbSimplexInterrupt.subscribe(self._interrupt)
        count, n = self.count, self.n
        empty = np.zeros(0, dtype=np.int32)
        lp.addRows(count, np.zeros(count), np.zeros(count), 0, np.zeros(count, np.int32),
                   empty, np.zeros(0))
        lp.addRows(n, np.ones(n), np.ones(n), 0, np.zeros(n, np.int32), empty, np.zeros(0))
        self.lp = lp
        for side in cuts:
            self.add_cut(side)

    def add_arcs(self, tails, heads):
        """Add the arcs tails[k] -> heads[k] (not yet in the LP) as columns."""
        keep = ~self.active[tails, heads]
        tails, heads = tails[keep], heads[keep]
        if len(tails) == 0:
            return
        count, n = self.count, self.n
        starts, indices, values = [], [], []
        for u, w in zip(tails.tolist(), heads.tolist()):
            starts.append(len(indices))
            indices += [u, w, count + self.owner[u]]
            values += [1.0, -1.0, 1.0]
            for row, side in enumerate(self.cuts):
                if side[self.owner[u]] and not side[self.owner[w]]:
                    indices.append(count + n + row)
                    values.append(1.0)
        inf = self.highspy.kHighsInf
        self.lp.addCols(len(tails), self.costs[tails, heads], np.zeros(len(tails)),
                        np.full(len(tails), inf), len(indices), np.array(starts, np.int32),
                        np.array(indices, np.int32), np.array(values))
        self.active[tails, heads] = True
        self.tails = np.concatenate([self.tails, tails])
        self.heads = np.concatenate([self.heads, heads])

    def add_cut(self, side):
        """Require a flow of at least 1 out of the targets ``side`` (a boolean mask)."""
        self.cuts.append(side)
        crossing = np.flatnonzero(side[self.owner[self.tails]] & ~side[self.owner[self.heads]])
        self.lp.addRows(1, np.ones(1), np.array([self.highspy.kHighsInf]), len(crossing),
                        np.zeros(1, np.int32), crossing.astype(np.int32),
                        np.ones(len(crossing)))

    def solve(self, deadline):
        """Solve the LP; return (flows, duals), or None once ``deadline`` expired."""
        if deadline.expired():
            return None
        self.deadline = deadline
        # HiGHS's time limit counts the object's whole run time, every solve's.
        self.lp.setOptionValue('time_limit', self.lp.getRunTime() + max(deadline.remaining(),
                                                                        1e-3))
        self.lp.run()
        status = self.lp.getModelStatus()
        if status == self.highspy.HighsModelStatus.kOptimal:
            solution = self.lp.getSolution()
            return np.array(solution.col_value), np.array(solution.row_dual)
        if deadline.expired():
            return None
        raise RuntimeError(f'HiGHS ended with {status}')

    def _interrupt(self, event):
        # Called by the simplex now and then: a cancel ends the solve.
        event.interrupt(self.deadline is not None and self.deadline.cancelled())

    def lagrangian(self, duals):
        """Return (bound, reduced costs) of ``duals`` over every arc (see the module)."""
        count, n = self.count, self.n
        potential = duals[:count]
        visit = duals[count:count + n]
        cut = np.maximum(duals[count + n:], 0.0)
        reduced = self.costs - potential[:, None] + potential[None, :] - visit[self.owner][:, None]
        if self.cuts:
            sides = np.array(self.cuts, dtype=np.float64)
            crossing = sides.T @ (cut[:, None] * (1.0 - sides))
            reduced -= crossing[self.owner][:, self.owner]
        # Arcs within a target are not variables: no tour uses one.
        reduced[self.owner[:, None] == self.owner[None, :]] = 0.0
        negative = np.minimum(reduced, 0.0)
        terms = np.array([visit.sum(), cut.sum(), negative.sum()])
        scale = np.abs(visit).sum() + cut.sum() - negative.sum()
        return float(terms.sum() - _ROUNDING * scale - 1e-12), reduced

    def target_flow(self, flows):
        """Return the (n, n) flow between targets of the LP's solution."""
        flow = np.zeros((self.n, self.n))
        np.add.at(flow, (self.owner[self.tails], self.owner[self.heads]), flows)
        return flow

    def node_flow(self, flows):
        """Return the flow out of every node."""
        out = np.zeros(self.count)
        np.add.at(out, self.tails, flows)
        return out


def _first_arcs(points, level):
    """Return arcs that hold a tour: every interval pair along our Euclidean tour."""
    order = euclidean_tour(points).tolist()
    tails, heads = [], []
    for a, b in zip(order, order[1:] + order[:1]):
        u, w = np.meshgrid(np.arange(level.first[a], level.first[a + 1]),
                           np.arange(level.first[b], level.first[b + 1]), indexing='ij')
        tails.append(u.ravel())
        heads.append(w.ravel())
    return np.concatenate(tails), np.concatenate(heads)


def _warm_up():
    """Compile (or load) the kernels before the first budget starts: once per process."""
    global _WARM
    if not _WARM:
        owner = np.arange(2, dtype=np.int64)
        costs = _arc_costs(np.zeros(2), np.ones(2), np.zeros(2), np.ones(2), owner,
                           np.full(2, -1, dtype=np.int64), np.zeros((0, 0)))
        _min_cut(np.zeros_like(costs))
        euclidean_tour(np.ascontiguousarray(np.random.default_rng(0).uniform(0.0, 1.0, (5, 2))))
        _WARM = True


_WARM = False


def dtsp_lower_bound(points, *, time_limit: float, turning_radius: float = 1.0, seed=None,
                     should_stop=None) -> LowerBound:
    """
    Return a proven lower bound on every closed Dubins tour through ``points``.

    Anytime: the bound rises with the budget (see the module docstring for the
    relaxation and why it stays a bound); the best bound of any solve is returned
    when ``time_limit`` runs out or ``should_stop`` turns True.  Deterministic:
    ``seed`` is checked as :func:`~wism_planner.solver.plan_tour` checks it and does
    not change the result.  Needs the ``highspy`` package (HiGHS).

    :param points: (n, 2) target positions in metres, n >= 1.
    :param time_limit: wall-clock budget in seconds.
    :param turning_radius: minimum turning radius in metres.
    :param should_stop: None, or polled between LP solves and by the simplex.
    :raises ValueError: on invalid points, budgets or radii, naming the argument.
    :raises ImportError: if highspy is missing.
    """
    _warm_up()
    started = time.perf_counter()
    pts = check_points(points)
    limit = check_positive_number(time_limit, 'time_limit')
    radius = check_turning_radius(turning_radius)
    check_seed(seed)
    n = len(pts)
    if n == 1:
        return LowerBound(0.0, METHOD, 0, 1, TWO_PI, StopReason.EXACT, 0.0)
    try:
        import highspy
    except ImportError as error:
        raise ImportError('dtsp_lower_bound needs highspy (HiGHS): pip install highspy') \
            from error
    deadline = Deadline(limit, should_stop, start=started)
    unit = np.ascontiguousarray(pts / radius)
    width = TWO_PI / _FIRST_INTERVALS
    intervals = [[(k * width, width) for k in range(_FIRST_INTERVALS)] for _ in range(n)]
    previous = np.full(n * _FIRST_INTERVALS, -1, dtype=np.int64)
    costs = np.zeros((0, 0))
    cuts = []
    carried = None
    best = 0.0
    levels = nodes = 0
    finest = TWO_PI
    stop = StopReason.TIME_LIMIT
    while not deadline.expired():
        level = _Level(highspy, unit, intervals, cuts, previous, costs)
        costs = level.costs
        level.add_arcs(*_first_arcs(unit, level))
        if carried is not None:
            level.add_arcs(*carried)
        solved = None
        while True:
            result = level.solve(deadline)
            if result is None:
                break
            solved = result
            flows, duals = result
            bound, reduced = level.lagrangian(duals)
            best = max(best, bound)
            priced = reduced < -1e-9
            priced &= ~level.active
            if priced.any():
                tails, heads = np.nonzero(priced)
                cheapest = np.argsort(reduced[tails, heads], kind='stable')
                cheapest = cheapest[:_PRICED_PER_NODE * level.count]
                level.add_arcs(tails[cheapest], heads[cheapest])
                continue
            flow = level.target_flow(flows)
            value, side = _min_cut(flow + flow.T) if n > 3 else (2.0, None)
            if value < 2.0 - _CUT_TOLERANCE:
                cuts.append(side)
                level.add_cut(side)
                continue
            break
        if solved is None:
            break
        levels += 1
        nodes, finest = level.count, float(level.widths.min())
        if result is None:
            break
        flows = np.concatenate([solved[0], np.zeros(len(level.tails) - len(solved[0]))])
        used = level.node_flow(flows) > _USED_FLOW
        grown = level.count + int(used.sum())
        if grown > MAX_NODES:
            stop = StopReason.K_MAX
            break
        # Halve the used intervals; carry the solution's arcs to every pair of children.
        children = []
        refined = []
        previous = []
        node = 0
        for i in range(n):
            rows = []
            for k, (low, w) in enumerate(intervals[i]):
                u = level.first[i] + k
                if used[u]:
                    rows += [(low, 0.5 * w), (low + 0.5 * w, 0.5 * w)]
                    children.append([node, node + 1])
                    previous += [-1, -1]
                    node += 2
                else:
                    rows.append((low, w))
                    children.append([node])
                    previous.append(u)
                    node += 1
            refined.append(rows)
        support = flows > 0.0
        pairs = [(a, b) for u, w in zip(level.tails[support].tolist(),
                                        level.heads[support].tolist())
                 for a in children[u] for b in children[w]]
        carried = tuple(np.array(column, dtype=np.int64) for column in zip(*pairs)) \
            if pairs else None
        intervals = refined
        previous = np.array(previous, dtype=np.int64)
    if deadline.cancelled():
        stop = StopReason.CANCELLED
    return LowerBound(best * radius, METHOD, levels, nodes, finest, stop,
                      time.perf_counter() - started)
