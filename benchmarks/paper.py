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
The paper's protocol (section VI): C_r = cost / baseline cost against the time limit.

Instances are uniform in a square of side sqrt(n / d) (seeds 1..instances); the
baseline is the Euclidean TSP sequence (LKH) with IRIS headings (k_max 1024).  Every
(method, time limit, run) is one ``plan_tour`` call with the run number as its seed;
deterministic methods (baseline, aa, sa) run once per instance.  Independent runs go
to ``--workers`` processes, or with ``--ray ADDRESS`` to a Ray cluster, one CPU per run
(``pip install -e '.[ray]'`` on every node).  Writes ``runs.csv`` (one row per run),
``summary.csv`` (per setup: mean, best, quartiles and worst C_r, and the seed spread:
worst / best - 1 among one instance's runs, mean and max over instances),
``provenance.json`` (the command, commit and machine, for
``benchmarks/results.py``) and, per setup, ``cr_n{n}_d{d}.png`` (C_r against time,
quartile boxes) and ``tour_n{n}_d{d}_{method}.png`` (example tours); prints the summary
and the fitness evaluation rates of WiSM-EA, WIRIS-EA and IRIS-EA at n = 100.

A short subset: `python benchmarks/paper.py --n 100 --density 1 --instances 3 --runs 2
--time-limits 1 10 --methods wism-ea baseline aa --out bench-out`
"""

import argparse
import ast
import csv
import json
import os
from pathlib import Path
import platform
import subprocess
import sys
import time

import numpy as np

from wism_planner.cluster import check_ray_address, import_ray, run_tasks
from wism_planner.instances import random_instance
from wism_planner.solver import plan_tour, warm_up

DETERMINISTIC = ('baseline', 'aa', 'sa')
FIELDS = ('n', 'density', 'instance', 'run', 'method', 'time_limit', 'time', 'cost', 'c_r',
          'estimate', 'evaluations', 'generations', 'lower_bound')


def method_call(name):
    """
    Return (method, options) of a method name.

    'sa8' -> ('sa', {'samples': 8}); 'awism-ea:local_search_share=0.3,k_max=256' ->
    ('awism-ea', {'local_search_share': 0.3, 'k_max': 256}) (plan_tour's options, values
    as Python literals); other names pass through.
    """
    if name.startswith('sa') and name[2:].isdigit():
        return 'sa', {'samples': int(name[2:])}
    method, _, settings = name.partition(':')
    options = {}
    for setting in filter(None, settings.split(',')):
        key, _, value = setting.partition('=')
        options[key] = ast.literal_eval(value)
    return method, options


# Methods whose kernels this process has loaded (or compiled).
_WARM = set()


def run_one(task):
    n, density, instance, run, name, limit, paper_timing = task
    points = random_instance(n, density, instance)
    method, options = method_call(name)
    if method not in _WARM:
        warm_up(method)
        _WARM.add(method)
    if method.endswith('-ea') and paper_timing:
        options['paper_timing'] = True
    seed = None if method in DETERMINISTIC else 1000 * instance + run
    tour = plan_tour(points, time_limit=limit, method=method, seed=seed, **options)
    return {'n': n, 'density': density, 'instance': instance, 'run': run, 'method': name,
            'time_limit': limit, 'time': tour.elapsed, 'cost': tour.cost,
            'estimate': tour.estimate, 'evaluations': tour.evaluations,
            'generations': tour.generations, 'lower_bound': tour.lower_bound,
            'sequence': tour.sequence, 'headings': tour.headings}


def write_provenance(path):
    """Write what made the results: the command, the commit and the machine."""
    try:
        commit = subprocess.run(['git', 'rev-parse', '--short', 'HEAD'], capture_output=True,
                                text=True, cwd=Path(__file__).parent, check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        commit = 'unknown'
    record = {'command': 'python benchmarks/paper.py ' + ' '.join(sys.argv[1:]),
              'commit': commit,
              'machine': f'{platform.machine()}, {os.cpu_count()} cores, Python '
                         f'{platform.python_version()}',
              'date': time.strftime('%Y-%m-%d')}
    with open(path, 'w', encoding='utf-8') as stream:
        json.dump(record, stream, indent=1)


def seed_spread(rows):
    """
    Return (mean, max) over instances of worst / best - 1 among one instance's runs.

    The runs differ in their seed only: the spread says how much a plan depends on it
    (0 for a single run).
    """
    costs = {}
    for row in rows:
        costs.setdefault(row['instance'], []).append(row['cost'])
    spreads = np.array([max(c) / min(c) - 1.0 for c in costs.values()])
    return spreads.mean(), spreads.max()


def summarise(rows):
    groups = {}
    for row in rows:
        key = (row['n'], row['density'], row['method'], row['time_limit'])
        groups.setdefault(key, []).append(row)
    summary = []
    for key in sorted(groups, key=lambda k: (k[0], k[1], k[2], k[3])):
        c_r = np.array([r['c_r'] for r in groups[key]])
        times = np.array([r['time'] for r in groups[key]])
        q1, median, q3 = np.quantile(c_r, [0.25, 0.5, 0.75])
        mean_spread, max_spread = seed_spread(groups[key])
        summary.append({'n': key[0], 'density': key[1], 'method': key[2],
                        'time_limit': key[3], 'runs': len(c_r), 'mean_c_r': c_r.mean(),
                        'q1': q1, 'median': median, 'q3': q3, 'mean_time': times.mean(),
                        'max_time': times.max(), 'best_c_r': c_r.min(), 'worst_c_r': c_r.max(),
                        'mean_seed_spread': mean_spread, 'max_seed_spread': max_spread})
    return summary


def figures(rows, out):
    import matplotlib

    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    setups = sorted({(r['n'], r['density']) for r in rows})
    for n, density in setups:
        fig, ax = plt.subplots(figsize=(7, 4.5), dpi=120)
        subset = [r for r in rows if r['n'] == n and r['density'] == density]
        methods = sorted({r['method'] for r in subset})
        for k, method in enumerate(methods):
            mine = [r for r in subset if r['method'] == method]
            limits = sorted({r['time_limit'] for r in mine})
            data = [[r['c_r'] for r in mine if r['time_limit'] == t] for t in limits]
            times = [np.mean([r['time'] for r in mine if r['time_limit'] == t]) for t in limits]
            color = f'C{k}'
            ax.boxplot(data, positions=times, widths=[0.15 * t for t in times],
                       manage_ticks=False, showfliers=False,
                       boxprops={'color': color}, whiskerprops={'color': color},
                       capprops={'color': color}, medianprops={'color': color})
            ax.plot(times, [np.mean(d) for d in data], 'o-', color=color, label=method, ms=4)
        ax.axhline(1.0, color='gray', lw=0.8, ls='--')
        ax.set_xscale('log')
        ax.set_xlabel('computational time [s]')
        ax.set_ylabel('C_r = cost / baseline cost')
        ax.set_title(f'n = {n}, d = {density:g}')
        ax.legend(fontsize=8)
        fig.tight_layout()
        fig.savefig(out / f'cr_n{n}_d{density:g}.png')
        plt.close(fig)


def example_tours(rows, out):
    from wism_planner.plotting import plot_tour

    for n, density in sorted({(r['n'], r['density']) for r in rows}):
        points = random_instance(n, density, 1)
        for method in sorted({r['method'] for r in rows}):
            mine = [r for r in rows if r['n'] == n and r['density'] == density and
                    r['method'] == method and r['instance'] == 1]
            if not mine:
                continue
            best = max(mine, key=lambda r: (r['time_limit'], -r['cost']))
            plot_tour(out / f'tour_n{n}_d{density:g}_{method}.png', points, best['sequence'],
                      best['headings'], 1.0,
                      f'{method}, n = {n}, d = {density:g}, {best["time_limit"]:g} s: '
                      f'cost {best["cost"]:.2f}, C_r {best["c_r"]:.3f}')


def evaluation_rates(seconds):
    points = random_instance(100, 1.0, 1)
    print(f'\nfitness evaluations per second at n = 100 ({seconds:g} s of EA each; the paper: '
          'WiSM-EA 75.4e3, WIRIS-EA 221, IRIS-EA 7.84)')
    # The exact fitnesses on one thread (the paper's setting) and on the default two.
    for method, options in (('wism-ea', {}), ('wiris-ea', {'fitness_threads': 1}),
                            ('wiris-ea', {}), ('iris-ea', {'fitness_threads': 1}),
                            ('iris-ea', {})):
        if method not in _WARM:
            warm_up(method)
            _WARM.add(method)
        tour = plan_tour(points, time_limit=seconds, method=method, seed=1, paper_timing=True,
                         **options)
        threads = tour.parameters.get('fitness_threads')
        label = method if method == 'wism-ea' else f'{method}, {threads} thread' + \
            ('s' if threads > 1 else '')
        print(f'  {label:>20}: {tour.evaluations / seconds:12,.1f} evaluations/s '
              f'({tour.evaluations} in {seconds:g} s, {tour.generations} generations)',
              flush=True)


def main():
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument('--n', type=int, nargs='+', default=[25, 100, 500])
    parser.add_argument('--density', type=float, nargs='+', default=[0.1, 1.0, 10.0])
    parser.add_argument('--instances', type=int, default=10)
    parser.add_argument('--runs', type=int, default=10)
    parser.add_argument('--methods', nargs='+', default=['wism-ea', 'iwism-ea', 'aa', 'sa8'],
                        help='methods; saK is SA with K headings, METHOD:OPTION=VALUE,... a '
                             'method with plan_tour options (the baseline always runs)')
    parser.add_argument('--time-limits', type=float, nargs='+', default=[1, 10, 60, 600])
    parser.add_argument('--paper-timing', action='store_true',
                        help='EA for the whole limit, then the final IRIS to completion')
    parser.add_argument('--workers', type=int, default=os.cpu_count() or 1,
                        help='local worker processes (with --ray local: its CPUs)')
    parser.add_argument('--ray', metavar='ADDRESS', default=None,
                        help="run on Ray: 'local', 'auto' or 'ray://HOST:PORT'")
    parser.add_argument('--out', default='bench-out', help='output folder')
    parser.add_argument('--rates-seconds', type=float, default=5.0,
                        help='EA seconds per method for the evaluation rates (0: skip)')
    args = parser.parse_args()
    if args.ray is not None:
        try:
            check_ray_address(args.ray)
            import_ray()
        except (ValueError, ImportError) as error:
            parser.error(str(error))
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    write_provenance(out / 'provenance.json')
    tasks = []
    for n in args.n:
        for density in args.density:
            for instance in range(1, args.instances + 1):
                tasks.append((n, density, instance, 0, 'baseline', 600.0, False))
                for name in args.methods:
                    method, _ = method_call(name)
                    if method == 'baseline':
                        continue
                    if method in DETERMINISTIC:
                        tasks.append((n, density, instance, 0, name, 600.0, False))
                        continue
                    for limit in args.time_limits:
                        for run in range(args.runs):
                            tasks.append((n, density, instance, run, name, limit,
                                          args.paper_timing))
    where = f'Ray ({args.ray})' if args.ray else f'{args.workers} workers'
    print(f'{len(tasks)} runs on {where}', flush=True)
    t0 = time.perf_counter()
    rows = [None] * len(tasks)
    failed = []
    for k, (position, outcome) in enumerate(run_tasks(run_one, [(task,) for task in tasks],
                                                      ray_address=args.ray,
                                                      workers=args.workers), 1):
        if isinstance(outcome, BaseException):
            failed.append(f'  {tasks[position]}: {type(outcome).__name__}: {outcome}')
        else:
            rows[position] = outcome
        if k % max(1, len(tasks) // 20) == 0:
            print(f'  {k}/{len(tasks)} runs, {time.perf_counter() - t0:.0f} s', flush=True)
    if failed:
        raise SystemExit('runs failed (n, d, instance, run, method, limit, paper timing):\n' +
                         '\n'.join(failed))
    baseline = {(r['n'], r['density'], r['instance']): r['cost'] for r in rows
                if r['method'] == 'baseline'}
    for r in rows:
        r['c_r'] = r['cost'] / baseline[(r['n'], r['density'], r['instance'])]
    with open(out / 'runs.csv', 'w', newline='', encoding='utf-8') as stream:
        writer = csv.DictWriter(stream, FIELDS, extrasaction='ignore')
        writer.writeheader()
        writer.writerows(rows)
    summary = summarise(rows)
    with open(out / 'summary.csv', 'w', newline='', encoding='utf-8') as stream:
        writer = csv.DictWriter(stream, list(summary[0]))
        writer.writeheader()
        writer.writerows(summary)
    # Spread: worst / best - 1 of one instance's runs (seeds), mean and max over instances.
    print(f'\n{"n":>4} {"d":>5} {"method":>10} {"limit":>6} {"runs":>4} | {"mean C_r":>8} '
          f'{"best":>6} {"q1":>6} {"median":>6} {"q3":>6} {"worst":>6} | {"spread":>6} '
          f'{"max":>6} | {"mean t":>7} {"max t":>7}')
    for s in summary:
        print(f'{s["n"]:4d} {s["density"]:5g} {s["method"]:>10} {s["time_limit"]:6g} '
              f'{s["runs"]:4d} | {s["mean_c_r"]:8.3f} {s["best_c_r"]:6.3f} {s["q1"]:6.3f} '
              f'{s["median"]:6.3f} {s["q3"]:6.3f} {s["worst_c_r"]:6.3f} | '
              f'{s["mean_seed_spread"]:6.1%} {s["max_seed_spread"]:6.1%} | '
              f'{s["mean_time"]:7.2f} {s["max_time"]:7.2f}')
    figures(rows, out)
    example_tours(rows, out)
    print(f'\nwrote {out}/runs.csv, summary.csv and figures ({time.perf_counter() - t0:.0f} s)')
    if args.rates_seconds > 0:
        evaluation_rates(args.rates_seconds)


if __name__ == '__main__':
    main()
