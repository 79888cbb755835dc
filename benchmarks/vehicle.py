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
The vehicle's problem: C_r per end mode and heading tolerance against the matching baseline.

For each instance (the paper's: n targets uniform in a square of density d), end mode
and heading tolerance it plans with ``--method`` and with ``baseline`` (LKH's Euclidean
order made a path, IRIS headings over the path with the same poses and intervals;
``--reference-limit`` seconds) and prints the mean C_r = cost / baseline cost.  The start
pose is the square's corner pointing at its centre; the end pose (mode ``pose``) the
opposite corner; target headings (for a tolerance) are uniform random, one per target,
and a tolerance t makes the interval heading +- t ('free': no intervals).  The
``closed-tour`` row is the paper's problem on the same instances, for comparison.

    python benchmarks/vehicle.py --n 100 --density 1 --time-limits 1 --instances 3
"""

import argparse
import math
import time

import numpy as np

from wism_planner.instances import random_instance
from wism_planner.problem import tolerance_intervals
from wism_planner.solver import plan_tour, warm_up

TOLERANCES = {'0': 0.0, 'pi/8': math.pi / 8, 'pi/2': math.pi / 2, 'free': None}
MODES = ('closed-tour', 'closed', 'open', 'pose')


def problem(n, density, instance, mode, tolerance):
    """Return plan_tour's keywords (points, start, end, heading_intervals) of one case."""
    points = random_instance(n, density, seed=instance)
    side = math.sqrt(n / density)
    start = (0.0, 0.0, math.pi / 4) if mode != 'closed-tour' else None
    end = {'closed-tour': 'closed', 'closed': 'closed', 'open': 'open',
           'pose': (side, side, math.pi / 4)}[mode]
    intervals = None
    if tolerance is not None:
        headings = np.random.default_rng(1000 + instance).uniform(0.0, 2.0 * math.pi, n)
        intervals = tolerance_intervals(headings, tolerance)
    return {'points': points, 'start': start, 'end': end, 'heading_intervals': intervals}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--n', type=int, default=100)
    parser.add_argument('--density', type=float, nargs='+', default=[0.1, 1.0, 10.0])
    parser.add_argument('--time-limits', type=float, nargs='+', default=[1.0, 10.0])
    parser.add_argument('--instances', type=int, default=3)
    parser.add_argument('--modes', nargs='+', choices=MODES, default=list(MODES))
    parser.add_argument('--tolerances', nargs='+', choices=list(TOLERANCES),
                        default=list(TOLERANCES))
    parser.add_argument('--method', default='awism-ea')
    parser.add_argument('--reference-limit', type=float, default=10.0,
                        help='budget of the baseline (s)')
    args = parser.parse_args()
    warm_up(args.method)
    warm_up('baseline')
    print(f'{args.method} against baseline ({args.reference_limit:g} s), n = {args.n}, '
          f'{args.instances} instances; mean C_r (mean elapsed / time_limit)')
    print('| density | mode | tolerance | ' +
          ' | '.join(f'{limit:g} s' for limit in args.time_limits) + ' |')
    print('|---|---|---|' + '---|' * len(args.time_limits))
    for density in args.density:
        for mode in args.modes:
            for name in args.tolerances:
                if mode == 'closed-tour' and name != 'free':
                    continue
                cells = []
                for limit in args.time_limits:
                    ratios, overruns = [], []
                    for instance in range(1, args.instances + 1):
                        case = problem(args.n, density, instance, mode, TOLERANCES[name])
                        reference = plan_tour(time_limit=args.reference_limit,
                                              method='baseline', **case)
                        started = time.perf_counter()
                        tour = plan_tour(time_limit=limit, method=args.method, seed=instance,
                                         **case)
                        overruns.append((time.perf_counter() - started) / limit)
                        ratios.append(tour.cost / reference.cost)
                    cells.append(f'{np.mean(ratios):.3f} ({np.mean(overruns):.2f})')
                print(f'| {density:g} | {mode} | {name} | ' + ' | '.join(cells) + ' |',
                      flush=True)


if __name__ == '__main__':
    main()
