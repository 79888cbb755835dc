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
Replanning: a short replan from the last tour against fresh plans of the new set.

For each instance (the paper's: n targets, density d) a ``--first``-second plan is the
tour the vehicle follows; then the set changes — one target added, one removed, or
the first 10 visited (the rest from the 10th target's pose, end 'open').  Each change is
planned ``--replan`` seconds from the last tour (``initial``), and fresh in ``--replan``
and in ``--first`` seconds.  Printed per change (means over the instances): the lengths
relative to the fresh ``--first``-second plan, the share of the last tour's consecutive
target pairs (among the targets both sets hold) that each plan keeps, and the seconds
from submitting the set to the planning service (the node's, warm-started from its plan
of the last set) to its path.

    python benchmarks/replan.py --instances 3
"""

import argparse
import time

import numpy as np

from wism_planner.instances import random_instance
from wism_planner.service import PlanningService
from wism_planner.solver import plan_tour, warm_up


def visiting_pairs(points, sequence, closed):
    """Return the path's consecutive target pairs, as pairs of positions."""
    ordered = [tuple(points[t]) for t in sequence]
    pairs = list(zip(ordered, ordered[1:])) + ([(ordered[-1], ordered[0])] if closed else [])
    return {frozenset(pair) for pair in pairs}


def kept_share(last, tour):
    """Return the share of the last tour's pairs (among shared targets) that ``tour`` keeps."""
    shared = {tuple(p) for p in tour.points} & {tuple(p) for p in last.points}
    order = [t for t in last.sequence if tuple(last.points[t]) in shared]
    old = visiting_pairs(last.points, order, last.end == 'closed')
    new = visiting_pairs(tour.points, tour.sequence, tour.end == 'closed')
    return len(old & new) / max(len(old), 1)


def changes(last, rng):
    """Return {name: plan_tour keywords} of the three changes of the last tour's set."""
    points = last.points
    order = last.sequence
    return {
        'one added': {'points': np.vstack([points, rng.uniform(points.min(), points.max(),
                                                               (1, 2))])},
        'one removed': {'points': np.delete(points, rng.integers(len(points)), axis=0)},
        'first 10 visited': {'points': points[order[10:]],
                             'start': (*points[order[9]], last.headings[9]), 'end': 'open'},
    }


def service_latency(last, case, budget):
    """Return seconds from submitting ``case`` to its path, after ``last``'s set in the service."""
    results = []
    svc = PlanningService({'time_limit': budget, 'seed': 1, 'use_start': 'start' in case,
                           'end': case.get('end', 'closed')},
                          on_result=lambda request, tour, poses: results.append(
                              time.perf_counter()), warm_up=False)
    svc.start()
    try:
        if 'start' in case:
            svc.set_pose('start', case['start'], 'map')
        for count, points in enumerate((last.points, case['points']), start=1):
            started = time.perf_counter()
            svc.submit(points, 'map')
            while len(results) < count and time.perf_counter() - started < 30.0:
                time.sleep(0.001)
        return results[-1] - started
    finally:
        svc.shutdown()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--n', type=int, default=100)
    parser.add_argument('--density', type=float, default=1.0)
    parser.add_argument('--instances', type=int, default=3)
    parser.add_argument('--first', type=float, default=5.0, help='the first plan (s)')
    parser.add_argument('--replan', type=float, default=0.3, help='the replan (s)')
    args = parser.parse_args()
    warm_up()
    rows = {}
    for instance in range(1, args.instances + 1):
        points = random_instance(args.n, args.density, seed=instance)
        last = plan_tour(points, time_limit=args.first, seed=instance)
        rng = np.random.default_rng(instance)
        for name, case in changes(last, rng).items():
            replan = plan_tour(time_limit=args.replan, seed=instance, initial=last, **case)
            fresh_long = plan_tour(time_limit=args.first, seed=instance, **case)
            fresh_short = plan_tour(time_limit=args.replan, seed=instance, **case)
            rows.setdefault(name, []).append((
                replan.cost / fresh_long.cost, fresh_short.cost / fresh_long.cost,
                kept_share(last, replan), kept_share(last, fresh_long),
                kept_share(last, fresh_short), service_latency(last, case, args.replan)))
    print(f'n = {args.n}, d = {args.density:g}, {args.instances} instances; lengths relative '
          f'to a fresh {args.first:g} s plan; pairs of the last tour kept')
    print(f'| change | replan {args.replan:g} s | fresh {args.replan:g} s | pairs kept: '
          f'replan / fresh {args.first:g} s / fresh {args.replan:g} s | set to path in the '
          'service (max) |')
    print('|---|---|---|---|---|')
    for name, values in rows.items():
        v = np.array(values)
        print(f'| {name} | {v[:, 0].mean():.3f} | {v[:, 1].mean():.3f} | {v[:, 2].mean():.2f} / '
              f'{v[:, 3].mean():.2f} / {v[:, 4].mean():.2f} | {v[:, 5].max():.3f} s |')


if __name__ == '__main__':
    main()
