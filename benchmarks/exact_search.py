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
The local search on true lengths alone: descent time, kicks per second and what it gains.

Starts from the baseline's sequence (LKH's Euclidean tour) with quick IRIS headings
(k_max 16, 2 % gap) on the paper's instances; prints, per (n, density), the mean length
after the descent and after ``--seconds`` of iterated search (kicks), both relative to
the baseline (LKH + full IRIS: C_r), the descent's time and the kicks per second.
"""

import argparse
import time

import numpy as np

from wism_planner.budget import Deadline
from wism_planner.dtp import solve_dtp
from wism_planner.etsp import etsp_sequence
from wism_planner.exact_search import improve_tour
from wism_planner.instances import random_instance


def main():
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument('--n', type=int, nargs='+', default=[25, 100, 500])
    parser.add_argument('--density', type=float, nargs='+', default=[0.1, 1.0, 10.0])
    parser.add_argument('--instances', type=int, default=3)
    parser.add_argument('--seconds', type=float, default=2.0, help='iterated search time')
    args = parser.parse_args()
    # Compile (or load) the kernels outside the clock.
    warm = random_instance(12, 1.0, seed=0)
    improve_tour(warm, np.arange(12), np.zeros(12), deadline=Deadline(60.0), max_kicks=1)
    print(f'{"n":>5} {"d":>5} | {"start":>6} {"descent":>8} {"iterated":>9} | '
          f'{"descent ms":>10} {"kicks/s":>8}')
    for n in args.n:
        for density in args.density:
            rows = []
            for instance in range(1, args.instances + 1):
                points = random_instance(n, density, instance)
                sequence = etsp_sequence(points)
                baseline = solve_dtp(points, sequence).cost
                quick = solve_dtp(points, sequence, k_max=16, gap_tolerance=0.02)
                t0 = time.perf_counter()
                descent = improve_tour(points, sequence, quick.headings, iterate=False)
                descent_seconds = time.perf_counter() - t0
                iterated = improve_tour(points, sequence, quick.headings,
                                        deadline=Deadline(args.seconds), seed=instance)
                rows.append((quick.cost / baseline, descent.cost / baseline,
                             iterated.cost / baseline, descent_seconds,
                             iterated.kicks / args.seconds))
            start, down, kicked, seconds, rate = np.mean(rows, axis=0)
            print(f'{n:>5} {density:>5g} | {start:>6.3f} {down:>8.3f} {kicked:>9.3f} | '
                  f'{1e3 * seconds:>10.1f} {rate:>8.0f}', flush=True)


if __name__ == '__main__':
    main()
