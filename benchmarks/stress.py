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
Every method outside the paper's box: C_r against the baseline, the budget, cancel.

For each stress case (clusters far below the turning radius, collinear targets,
survey rows, very sparse and very dense sets, n = 2000 and 5000) and each method it
prints C_r = cost / baseline cost (the baseline, LKH's Euclidean tour with IRIS
headings, is planned once per case with ``--reference-limit`` seconds) and elapsed /
time_limit, plus the stop reason and how many phases the budget cut.  ``--cancel``
also measures how long each method takes to return after ``should_stop`` turns
True in each phase.  Peak RSS is printed at the end (run one ``--case`` per process
for a per-case figure).

    python benchmarks/stress.py --time-limit 1 5 --methods awism-ea baseline
"""

import argparse
import math
import resource
import threading
import time

from wism_planner.instances import (clustered_instance, collinear_instance, random_instance,
                                    survey_instance)
from wism_planner.solver import METHOD_PHASES, METHODS, plan_tour, warm_up

CASES = {
    'clusters 20x5 at 0.01 rho': lambda: clustered_instance(20, 5, spacing=0.01, seed=1),
    'collinear 7 at 0.01 rho': lambda: collinear_instance(7, spacing=0.01),
    'survey rows 15x6': lambda: survey_instance(15, 6, along=0.3, between=0.4),
    'n=100 d=0.01 (sparse)': lambda: random_instance(100, 0.01, seed=2),
    'n=100 d=100 (dense)': lambda: random_instance(100, 100.0, seed=3),
    'n=100 d=1': lambda: random_instance(100, 1.0, seed=4),
    'n=2000 d=1': lambda: random_instance(2000, 1.0, seed=5),
    'n=5000 d=1': lambda: random_instance(5000, 1.0, seed=6),
}


def cancel_latency(points, method, phase):
    """Seconds from should_stop turning True (on entering ``phase``) to the return."""
    stop = threading.Event()
    marks = []

    def cancel():
        if not stop.is_set():
            marks.append(time.perf_counter())
            stop.set()

    def on_progress(event):
        if event.phase == phase:
            cancel()

    timer = None
    if not METHOD_PHASES[method]:
        # 'aa' and 'sa' report no phases: cancel after the given seconds instead.
        timer = threading.Timer(float(phase.split()[1]), cancel)
        timer.start()
    # Generation caps let the run reach the final IRIS within seconds.
    options = {}
    if method in ('wiris-ea', 'iris-ea'):
        options = {'max_generations': 2, 'population_size': 6, 'elite_size': 2}
    elif 'search' in METHOD_PHASES[method]:
        options = {'max_generations': 20}
    plan_tour(points, time_limit=30.0, method=method, seed=0, on_progress=on_progress,
              should_stop=stop.is_set, **options)
    returned = time.perf_counter()
    if timer is not None:
        timer.cancel()
    return returned - marks[0] if marks else math.nan


def main():
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--time-limit', type=float, nargs='+', default=[5.0])
    parser.add_argument('--methods', nargs='+', choices=METHODS, default=list(METHODS))
    parser.add_argument('--case', nargs='+', choices=list(CASES), default=list(CASES))
    parser.add_argument('--reference-limit', type=float, default=60.0,
                        help='seconds for the baseline each C_r divides by')
    parser.add_argument('--cancel', action='store_true',
                        help='also measure cancel latency per phase (n = 300 and the case)')
    args = parser.parse_args()
    for method in args.methods:
        warm_up(method)
    print('| case | n | method | time_limit s | elapsed / time_limit | C_r | stop | cut |')
    print('|---|---|---|---|---|---|---|---|')
    worst_overrun = 0.0
    for case in args.case:
        points = CASES[case]()
        reference = plan_tour(points, time_limit=args.reference_limit, method='baseline')
        for limit in args.time_limit:
            for method in args.methods:
                t0 = time.perf_counter()
                tour = plan_tour(points, time_limit=limit, method=method, seed=0)
                elapsed = time.perf_counter() - t0
                tolerance = max(0.05 * limit, 0.05)
                worst_overrun = max(worst_overrun, (elapsed - limit) / tolerance)
                ratio = tour.cost / reference.cost if reference.cost > 0 else 1.0
                print(f'| {case} | {len(points)} | {method} | {limit:g} | '
                      f'{elapsed / limit:.3f} | {ratio:.3f} | {tour.stop_reason} | '
                      f'{len(tour.warnings)} |', flush=True)
    print(f'\nworst overrun: {worst_overrun:.2f} of the tolerance max(5 %, 50 ms) '
          '(<= 1 holds the promise)')
    if args.cancel:
        points = random_instance(300, 1.0, seed=7)
        print('\n| method | cancelled in | ms to return |')
        print('|---|---|---|')
        for method in args.methods:
            for phase in METHOD_PHASES[method] or ('after 0.05 s', 'after 0.3 s'):
                latency = cancel_latency(points, method, phase)
                shown = '(not reached)' if math.isnan(latency) else f'{1000 * latency:.1f}'
                print(f'| {method} | {phase} | {shown} |', flush=True)
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(f'\npeak RSS: {peak:.0f} MB')


if __name__ == '__main__':
    main()
