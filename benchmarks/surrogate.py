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
The windowing surrogate: window accuracy, tour ranking quality and speed.

For each model file (default: the shipped model):

1. Window level, on fresh windows labelled by open IRIS (gap 0.1 %): the paper's
   distribution (i.i.d. N(0, 1) coordinates) and windows of sequences on the paper's
   instances (n = 100, d = 0.1, 1, 10; half from random permutations, half from
   near-optimal Euclidean tours): MSE on the standardized cost (the paper: 1.94e-2),
   mean relative error, mean estimate / label.
2. Tour level, on the paper's instances: sequences of mixed quality (random
   permutations, Euclidean tours perturbed by random inversions, WiSM-EA populations
   after 10, 100 and 1000 generations and at the end of a run, and that converged final
   population) against their closed IRIS cost (k_max 1024, gap 0.1 %): Kendall tau and
   Spearman rho, overall, on the EA stages and within the final population, and
   estimate / cost (``--wiris`` adds the same for near-exact window costs: the
   windowing's own ceiling).
3. Speed on one core at n = 100: microseconds per window uncached and cached, tour
   estimates per second with every window cached, and the evaluation rate of the EA;
   then the EA-like workload: reversal mutants of a converged population's members
   with the table warm, summed whole and from the parent's estimate.

`python benchmarks/surrogate.py --models a.npz b.npz --samples 4000 --sequences 20`
"""

import argparse
import time

import numba as nb
import numpy as np

from wism_planner.dtp import solve_dtp
from wism_planner.ea import EAParameters, evolve, random_population, simple_inversion
from wism_planner.etsp import etsp_sequence
from wism_planner.instances import random_instance
from wism_planner.surrogate import (DEFAULT_MODEL, inversion_estimate, load_model,
                                    sequence_estimate, TourEstimator)
from wism_planner.windows import WindowedIris, windows


def ranks(values):
    order = np.argsort(values, kind='mergesort')
    out = np.empty(len(values))
    out[order] = np.arange(len(values))
    return out


def kendall_tau(a, b):
    """Kendall's tau-a over all pairs."""
    a, b = np.asarray(a), np.asarray(b)
    sa = np.sign(a[:, None] - a[None, :])
    sb = np.sign(b[:, None] - b[None, :])
    n = len(a)
    return float((sa * sb).sum() / (n * (n - 1)))


def spearman_rho(a, b):
    return float(np.corrcoef(ranks(a), ranks(b))[0, 1])


def open_labels(windows_xy):
    order = np.arange(windows_xy.shape[1])
    return np.array([solve_dtp(w, order, closed=False, gap_tolerance=1e-3).cost
                     for w in windows_xy])


def window_sets(samples, rng):
    """(name, windows at unit radius, labels) for each held-out window set."""
    sets = []
    normal = rng.standard_normal((samples, 4, 2))
    sets.append(('N(0,1)', normal))
    for density in (0.1, 1.0, 10.0):
        points = random_instance(100, density, seed=101)
        tour = etsp_sequence(points)
        rows = []
        for k in range(-(-samples // 200)):
            seq = tour if k % 2 else rng.permutation(100)
            rows.append(points[windows(seq, 3)])
        sets.append((f'n=100 d={density:g}', np.concatenate(rows)[:samples]))
    return [(name, w, open_labels(w)) for name, w in sets]


def perturbed(sequence, moves, rng):
    seq = sequence.copy()
    child = np.empty_like(seq)
    for _ in range(moves):
        i, j = np.sort(rng.choice(len(seq), 2, replace=False))
        simple_inversion(seq, i, j, child)
        seq, child = child, seq
    return seq


def tour_sets(count, rng, model, seconds):
    """Per density: points, the sequences and their kind, and closed IRIS costs."""
    out = []
    for density in (0.1, 1.0, 10.0):
        points = random_instance(100, density, seed=202)
        tour = etsp_sequence(points)
        sequences = [rng.permutation(100) for _ in range(count)]
        kinds = ['random'] * count
        for k in range(count):
            sequences.append(perturbed(tour, 1 + k % 10, rng))
            kinds.append('perturbed')
        # EA populations at four stages of one run (the same seed, stopped after more and
        # more generations, the last one by the clock), then its converged final population.
        initial = random_population(100, 100, rng)
        seed = int(rng.integers(1 << 31))
        for stage, generations in enumerate((10, 100, 1000, None)):
            result = evolve(initial, EAParameters(), surrogate=TourEstimator(points, model),
                            seed=seed, max_generations=generations,
                            deadline=time.perf_counter() + seconds)
            unique = np.unique(result.final_population, axis=0)
            take = count // 4 if generations is not None else count
            for seq in unique[rng.permutation(len(unique))[:take]]:
                sequences.append(seq)
                kinds.append('ea' if generations is not None else 'final')
        costs = np.array([solve_dtp(points, s, gap_tolerance=1e-3).cost for s in sequences])
        out.append((density, points, np.array(sequences), np.array(kinds), costs))
    return out


def speed(model, rng):
    points = random_instance(100, 1.0, seed=303)
    estimator = TourEstimator(points, model)
    population = np.stack([rng.permutation(100) for _ in range(2000)])
    estimator.population_estimates(population[:2])
    estimator.clear_cache()
    t0 = time.perf_counter()
    estimator.population_estimates(population)
    uncached = (time.perf_counter() - t0) / (2000 * 100)
    hot = np.stack([population[0]] * 20000)
    t0 = time.perf_counter()
    estimator.population_estimates(hot)
    hot_seconds = time.perf_counter() - t0
    result = evolve(random_population(100, 100, rng), EAParameters(), surrogate=estimator,
                    seed=1, deadline=time.perf_counter() + 3.0)
    return uncached, hot_seconds / (20000 * 100), 20000 / hot_seconds, \
        result.evaluations / result.elapsed


@nb.njit(nogil=True)
def _mutant_estimates(population, fitness, origins, children, whole, pts, model, cache, work):
    """Estimate each mutant, summed whole or from its parent's estimate."""
    total = 0.0
    for c in range(children.shape[0]):
        a, i, j = origins[c, 0], origins[c, 1], origins[c, 2]
        if whole:
            total += sequence_estimate(pts, children[c], model, cache, work)
        else:
            total += inversion_estimate(pts, population[a], fitness[a], i, j, children[c],
                                        model, cache, work)
    return total


def ea_like_speed(model, rng, mutants=20000):
    """Tours/s on the EA's mutants: (summed whole, from the parent's estimate)."""
    points = random_instance(100, 1.0, seed=303)
    estimator = TourEstimator(points, model)
    run = evolve(random_population(100, 100, rng), EAParameters(), surrogate=estimator,
                 seed=2, deadline=time.perf_counter() + 2.0)
    population = run.final_population
    fitness = estimator.population_estimates(population)
    arguments = estimator.kernel_arguments()

    def batch():
        origins = np.empty((mutants, 3), dtype=np.int64)
        children = np.empty((mutants, 100), dtype=np.int64)
        for c in range(mutants):
            i, j = np.sort(rng.choice(100, 2, replace=False))
            origins[c] = (rng.integers(len(population)), i, j)
            simple_inversion(population[origins[c, 0]], i, j, children[c])
        return origins, children

    # Warm: the table holds what earlier generations of mutants looked up.
    for whole in (True, False):
        _mutant_estimates(population, fitness, *batch(), whole, *arguments)
    rates = []
    for whole in (True, False):
        origins, children = batch()
        t0 = time.perf_counter()
        _mutant_estimates(population, fitness, origins, children, whole, *arguments)
        rates.append(mutants / (time.perf_counter() - t0))
    return rates


def main():
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument('--models', nargs='+', default=[str(DEFAULT_MODEL)])
    parser.add_argument('--samples', type=int, default=4000, help='windows per window set')
    parser.add_argument('--sequences', type=int, default=20,
                        help='sequences of each kind per density')
    parser.add_argument('--ea-seconds', type=float, default=2.0,
                        help='EA run that provides the EA-population sequences')
    parser.add_argument('--seed', type=int, default=0)
    parser.add_argument('--wiris', action='store_true',
                        help='also rank the sequences by WIRIS (open IRIS windows, k_max 64): '
                             'the ceiling of the windowed estimate with near-exact windows')
    args = parser.parse_args()
    rng = np.random.default_rng(args.seed)
    models = [(path, load_model(path)) for path in args.models]
    t0 = time.perf_counter()
    sets = window_sets(args.samples, rng)
    print(f'labelled {sum(len(s[2]) for s in sets)} windows in {time.perf_counter() - t0:.0f} s')
    print('\nwindow level: MSE on the standardized cost | mean relative error | '
          'mean estimate/label')
    for path, model in models:
        print(f'  {path}: {model.features} features, {model.target} target, hidden '
              f'{model.hidden_sizes}, {model.parameter_count} parameters')
        for name, windows_xy, labels in sets:
            predicted = model.predict(windows_xy)
            mse = np.mean((predicted - labels) ** 2) / np.var(labels)
            relative = np.mean(np.abs(predicted - labels) / labels)
            ratio = np.mean(predicted / labels)
            print(f'    {name:>14}: {mse:9.3e} | {100 * relative:6.2f} % | {ratio:.4f}')
    print('\ntour level (closed IRIS cost, n = 100): Kendall tau / Spearman rho, all | '
          'EA stages | Kendall tau in the final population; mean estimate/cost')
    for path, model in models:
        print(f'  {path}')
        sets = tour_sets(args.sequences, rng, model, args.ea_seconds)
        for density, points, sequences, kinds, costs in sets:
            estimates = TourEstimator(points, model).population_estimates(sequences)
            ea = kinds == 'ea'
            final = kinds == 'final'
            rows = [('model', estimates)]
            if args.wiris:
                wiris = WindowedIris(points, k_max=64)
                rows.append(('WIRIS', np.array([wiris.tour_estimate(s) for s in sequences])))
            for name, values in rows:
                print(f'    d = {density:4g} {name:>5}: all {kendall_tau(values, costs):.3f} / '
                      f'{spearman_rho(values, costs):.3f} | EA stages '
                      f'{kendall_tau(values[ea], costs[ea]):.3f} / '
                      f'{spearman_rho(values[ea], costs[ea]):.3f} | final population '
                      f'{kendall_tau(values[final], costs[final]):.3f}; estimate/cost '
                      f'{np.mean(values / costs):.4f} ({len(costs)} sequences)')
    print('\nspeed (one core, n = 100): us/window uncached | us/window cached | '
          'cached tours/s | EA evaluations/s')
    for path, model in models:
        uncached, cached, tours, ea_rate = speed(model, rng)
        print(f'  {path}: {1e6 * uncached:.3f} | {1e6 * cached:.4f} | {tours:,.0f} | '
              f'{ea_rate:,.0f}')
    print('\nEA-like workload (one core, n = 100, reversal mutants, warm table): tours/s '
          'summed whole | from the parent estimate')
    for path, model in models:
        whole, delta = ea_like_speed(model, rng)
        print(f'  {path}: {whole:,.0f} | {delta:,.0f}')


if __name__ == '__main__':
    main()
