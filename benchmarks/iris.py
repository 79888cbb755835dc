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
IRIS on the paper's instances: time to a 1 % gap, and the result at k_max = 1024.

Instances are uniform in a square of side sqrt(n / d) (seeds 1..instances), visited in
a near-optimal Euclidean TSP order (LKH).  One core; prints one row per instance and a
mean per setup: `python benchmarks/iris.py --n 100 --density 1 --instances 10`.
"""

import argparse

import numpy as np

from wism_planner import solve_dtp
from wism_planner.etsp import etsp_sequence
from wism_planner.instances import random_instance


def main():
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument('--n', type=int, nargs='+', default=[25, 100, 500])
    parser.add_argument('--density', type=float, nargs='+', default=[0.1, 1.0, 10.0])
    parser.add_argument('--instances', type=int, default=3, help='instances per setup')
    parser.add_argument('--k-max', type=int, default=1024)
    parser.add_argument('--time-limit', type=float, default=120.0,
                        help='per solve, seconds (a safety net; reported if hit)')
    args = parser.parse_args()

    # Compile or load the kernels of the timed runs measured below.
    solve_dtp(random_instance(6, 1.0, 0), np.arange(6), time_limit=args.time_limit)
    print(f'{"n":>4} {"d":>5} {"inst":>4} | {"t(gap<=1%) s":>12} | {"cost":>10} {"lower":>10} '
          f'{"gap %":>7} {"time s":>7} {"max k":>5} {"stop":>10}')
    for n in args.n:
        for density in args.density:
            rows = []
            for seed in range(1, args.instances + 1):
                points = random_instance(n, density, seed)
                sequence = etsp_sequence(points)
                quick = solve_dtp(points, sequence, gap_tolerance=0.01,
                                  time_limit=args.time_limit)
                full = solve_dtp(points, sequence, gap_tolerance=0.0, k_max=args.k_max,
                                 time_limit=args.time_limit)
                rows.append((quick.elapsed, quick.gap <= 0.01, full.gap, full.elapsed))
                reached = ' ' if quick.gap <= 0.01 else '*'
                print(f'{n:4d} {density:5g} {seed:4d} | {quick.elapsed:11.3f}{reached} | '
                      f'{full.cost:10.3f} {full.lower_bound:10.3f} {100 * full.gap:7.3f} '
                      f'{full.elapsed:7.3f} {full.max_intervals:5d} {full.stop_reason:>10}',
                      flush=True)
            quick_t, reached, gap, full_t = np.mean(rows, axis=0)
            print(f'{n:4d} {density:5g} mean | {quick_t:12.3f} | {"":10} {"":10} '
                  f'{100 * gap:7.3f} {full_t:7.3f}  1 % reached in {100 * reached:.0f} %',
                  flush=True)
    print('* = the 1 % gap was not reached by k_max; the time is until k_max.')


if __name__ == '__main__':
    main()
