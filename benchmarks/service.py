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
Latency of the planning service (what the ROS node wraps), without ROS.

Measures the cold start (service start to 'ready': loading the kernels, or with nothing
to load, at once), then for n = 25 and 100, over ``--repeats`` different target sets: the
time from ``submit`` to the first progress report (the first ``best_cost`` message) and to
the result (the published path), against the ``time_limit`` budget.  Prints p50 / p95, how
many of the paths were first-aid, their mean cost, and the cost stream of the first run
(what ``best_cost`` / ``best_estimate`` carry).  With an empty numba cache
(``NUMBA_CACHE_DIR=$(mktemp -d)``; its warm-up records go there too) the service is ready
at once and plans first-aid paths until its method has compiled (printed when it has): the
first runs are those; then the same sets are timed again.

`python benchmarks/service.py --time-limit 1.0 --repeats 20`
"""

import argparse
import threading
import time

import numpy as np

from wism_planner.instances import random_instance
from wism_planner.service import PlanningService
from wism_planner.solver import DEFAULT_METHOD, is_warm


def main():
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument('--n', type=int, nargs='+', default=[25, 100])
    parser.add_argument('--time-limit', type=float, default=1.0)
    parser.add_argument('--repeats', type=int, default=20)
    args = parser.parse_args()
    marks = {}
    first_run = {'events': []}
    done = threading.Event()

    warm_at = []

    def on_log(level, message):
        if message.startswith(f'method {DEFAULT_METHOD} ready'):
            warm_at.append(time.perf_counter())

    def on_progress(request, event):
        marks.setdefault('first', time.perf_counter())
        if first_run.setdefault('request', request) is request:
            first_run['events'].append(event)

    def on_result(request, tour, poses):
        marks['result'] = time.perf_counter()
        marks['method'] = tour.method
        marks['cost'] = tour.cost
        first_run.setdefault('tour', tour)
        done.set()

    t0 = time.perf_counter()
    service = PlanningService({'time_limit': args.time_limit, 'seed': 1},
                              on_result=on_result, on_progress=on_progress, on_log=on_log)
    service.start()
    while not service.ready:
        time.sleep(0.001)
    cold = not is_warm(DEFAULT_METHOD)
    if cold:
        print(f'ready (first-aid paths while {DEFAULT_METHOD} compiles): '
              f'{time.perf_counter() - t0:.2f} s')
    else:
        print(f'ready (kernels loaded, warm-up plan): {time.perf_counter() - t0:.2f} s')

    def measure():
        for n in args.n:
            first, result, first_aid, costs = [], [], 0, []
            for k in range(args.repeats):
                marks.clear()
                done.clear()
                points = random_instance(n, 1.0, seed=1000 + k)
                t_submit = time.perf_counter()
                service.submit(points, 'map')
                done.wait(args.time_limit + 30.0)
                first_aid += marks['method'] == 'first-aid'
                # A first-aid plan reports no progress: its result is its first cost.
                first.append(marks.get('first', marks['result']) - t_submit)
                result.append(marks['result'] - t_submit)
                costs.append(marks['cost'])
            f50, f95 = np.percentile(first, [50, 95]) * 1e3
            r50, r95 = np.percentile(result, [50, 95])
            print(f'n = {n:3d}: first best_cost p50 {f50:6.1f} ms, p95 {f95:6.1f} ms | path '
                  f'p50 {r50:.3f} s, p95 {r95:.3f} s, max {max(result):.3f} s '
                  f'(time_limit {args.time_limit:g} s), {first_aid} first-aid, mean cost '
                  f'{np.mean(costs):.1f} m', flush=True)

    try:
        measure()
        if cold:
            while not warm_at:
                time.sleep(0.01)
            print(f'{DEFAULT_METHOD} ready after {warm_at[0] - t0:.2f} s')
            # The last set is planned again by the method, unasked: not one to time.
            while service.busy:
                time.sleep(0.01)
            # The cost stream below is the first warm run's (a first-aid plan has none).
            first_run.clear()
            first_run['events'] = []
            measure()
    finally:
        service.shutdown()
    print(f'cost stream of the first run (n = {args.n[0]}): elapsed s, phase, best_cost m, '
          'best_estimate m')
    for event in first_run['events']:
        print(f'  {event.elapsed:7.3f}  {event.phase:9s}  {event.best_cost:10.3f}  '
              f'{event.best_estimate:10.3f}')
    print(f'  published path: {first_run["tour"].cost:.3f} m')


if __name__ == '__main__':
    main()
