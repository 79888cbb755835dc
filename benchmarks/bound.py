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
The proven DTSP lower bound against the best tour we plan and the Euclidean tour.

For each instance (the paper's: n targets uniform in a square of density d, seeds
1..instances) it plans ``--plan-time`` seconds with awism-ea, computes
``dtsp_lower_bound`` for ``--bound-times`` seconds each, and prints per n, density and
bound time the mean of bound / tour, of the Euclidean tour (LKH) / tour and of
bound / Euclidean tour, with the bound's refinement levels and heading intervals.

    python benchmarks/bound.py --n 20 100 --density 0.1 1 10 --bound-times 30 60
"""

import argparse

import numpy as np

from wism_planner import dtsp_lower_bound, plan_tour
from wism_planner.etsp import etsp_sequence
from wism_planner.instances import random_instance
from wism_planner.solver import warm_up


def euclidean_length(points, sequence) -> float:
    """Return the closed Euclidean tour's length (m)."""
    ordered = points[sequence]
    return float(np.linalg.norm(ordered - np.roll(ordered, -1, axis=0), axis=1).sum())


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--n', type=int, nargs='+', default=[20, 100])
    parser.add_argument('--density', type=float, nargs='+', default=[0.1, 1.0, 10.0])
    parser.add_argument('--instances', type=int, default=2)
    parser.add_argument('--plan-time', type=float, default=10.0)
    parser.add_argument('--bound-times', type=float, nargs='+', default=[30.0, 60.0])
    args = parser.parse_args()
    warm_up()
    dtsp_lower_bound(random_instance(5, 1.0, seed=0), time_limit=0.1)
    print(f'dtsp_lower_bound against an awism-ea plan of {args.plan_time:g} s and the '
          f'Euclidean tour (LKH), {args.instances} instances; means')
    print('| n | density | bound time | bound / tour | Euclidean / tour | bound / Euclidean | '
          'levels | intervals |')
    print('|---|---|---|---|---|---|---|---|')
    for n in args.n:
        for density in args.density:
            rows = {limit: [] for limit in args.bound_times}
            for instance in range(1, args.instances + 1):
                points = random_instance(n, density, seed=instance)
                tour = plan_tour(points, time_limit=args.plan_time, seed=instance)
                euclidean = euclidean_length(points, etsp_sequence(points))
                for limit in args.bound_times:
                    bound = dtsp_lower_bound(points, time_limit=limit)
                    rows[limit].append((bound.value / tour.cost, euclidean / tour.cost,
                                        bound.value / euclidean, bound.levels, bound.nodes))
            for limit, values in rows.items():
                mean = np.mean(values, axis=0)
                print(f'| {n} | {density:g} | {limit:g} s | {mean[0]:.3f} | {mean[1]:.3f} | '
                      f'{mean[2]:.3f} | {mean[3]:.1f} | {mean[4]:.0f} |', flush=True)


if __name__ == '__main__':
    main()
