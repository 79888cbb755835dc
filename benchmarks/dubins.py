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
Dubins kernel speed: ns per evaluation of the batch and scalar kernels, the DIP and OMPL.

Also measures the numba compile time of the whole geometric core, cold (an empty
cache directory, in a fresh interpreter) and from the cache.  Prints its figures.
"""

import argparse
import os
import subprocess
import sys
import tempfile
import time

import numba as nb
import numpy as np

from wism_planner.dubins import dubins_length_kernel, dubins_lengths, dubins_lengths_kernel
from wism_planner.intervals import dip_kernel

WARM_UP = """
import time
t0 = time.perf_counter()
import numpy as np
from wism_planner import dubins_lengths, sample_maneuver, solve_dtp, dip_length
dubins_lengths(np.zeros((1, 3)), np.ones((1, 3)))
sample_maneuver((0, 0, 0), (1, 1, 1), 1.0, 0.1)
dip_length((0, 0), (0, 1), (1, 1), (0, 1))
solve_dtp(np.random.default_rng(0).uniform(-2, 2, (6, 2)), np.arange(6))
solve_dtp(np.random.default_rng(0).uniform(-2, 2, (6, 2)), np.arange(6), closed=False)
print(time.perf_counter() - t0)
"""


@nb.njit(nogil=True, error_model='numpy')
def _scalar_loop(x1, y1, t1, x2, y2, t2):
    """Sum the lengths one scalar call at a time, as the local search and the DIP call it."""
    total = 0.0
    for i in range(x1.shape[0]):
        total += dubins_length_kernel(x1[i], y1[i], t1[i], x2[i], y2[i], t2[i], 1.0)
    return total


@nb.njit(nogil=True, error_model='numpy')
def _dip_loop(x1, y1, a1, w1, x2, y2, a2, w2):
    """Sum the DIP lengths one call at a time, as IRIS's lower bound calls it."""
    total = 0.0
    for i in range(x1.shape[0]):
        total += dip_kernel(x1[i], y1[i], a1[i], w1[i], x2[i], y2[i], a2[i], w2[i])[0]
    return total


def dip_nanoseconds(rng, n, repeats):
    """Return ns per DIP call on random pairs, interval widths as IRIS's (2*pi / 2^(1..6))."""
    columns = []
    for _ in range(2):
        columns += [rng.uniform(-5, 5, n), rng.uniform(-5, 5, n), rng.uniform(0, 2 * np.pi, n),
                    2 * np.pi / 2.0 ** rng.integers(1, 7, n)]
    _dip_loop(*(c[:10] for c in columns))
    seconds = []
    for _ in range(repeats):
        t = time.perf_counter()
        _dip_loop(*columns)
        seconds.append(time.perf_counter() - t)
    return 1e9 * min(seconds) / n


def compile_seconds(cache_dir):
    env = dict(os.environ, NUMBA_CACHE_DIR=cache_dir)
    out = subprocess.run([sys.executable, '-c', WARM_UP], env=env, check=True,
                         capture_output=True, text=True)
    return float(out.stdout.strip().splitlines()[-1])


def main():
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument('--pairs', type=int, default=1_000_000,
                        help='pairs for the batch kernel')
    parser.add_argument('--ompl-pairs', type=int, default=100_000, help='pairs for OMPL')
    parser.add_argument('--repeats', type=int, default=5)
    args = parser.parse_args()

    rng = np.random.default_rng(0)
    n = args.pairs
    starts = np.column_stack([rng.uniform(-5, 5, (n, 2)), rng.uniform(-np.pi, np.pi, n)])
    ends = np.column_stack([rng.uniform(-5, 5, (n, 2)), rng.uniform(-np.pi, np.pi, n)])
    dubins_lengths(starts[:10], ends[:10])
    columns = [np.ascontiguousarray(c) for c in (*starts.T, *ends.T)]
    out = np.empty(n)
    kernel = []
    api = []
    scalar = []
    _scalar_loop(*(c[:10] for c in columns))
    for _ in range(args.repeats):
        t = time.perf_counter()
        _scalar_loop(*columns)
        scalar.append(time.perf_counter() - t)
        t = time.perf_counter()
        dubins_lengths_kernel(*columns, 1.0, out)
        kernel.append(time.perf_counter() - t)
        t = time.perf_counter()
        dubins_lengths(starts, ends, 1.0)
        api.append(time.perf_counter() - t)
    print(f'batch kernel (1-D columns): {1e9 * min(kernel) / n:.1f} ns per evaluation '
          f'(best of {args.repeats}, {n} pairs, one thread)')
    print(f'dubins_lengths (N x 3 arrays, incl. validation and copies): '
          f'{1e9 * min(api) / n:.1f} ns per evaluation')
    print(f'scalar kernel (dubins_length_kernel called in a numba loop, not vectorised): '
          f'{1e9 * min(scalar) / n:.1f} ns per evaluation')
    print(f'DIP (dip_kernel called in a numba loop, IRIS-like interval widths): '
          f'{dip_nanoseconds(rng, n // 5, args.repeats):.0f} ns per call')

    try:
        from ompl import base as ob
    except ImportError:
        print('OMPL not installed (pip install ompl): skipped')
    else:
        m = args.ompl_pairs
        space = ob.DubinsStateSpace(1.0)
        a = space.allocState()
        b = space.allocState()
        t = time.perf_counter()
        for s, e in zip(starts[:m].tolist(), ends[:m].tolist()):
            a.setX(s[0])
            a.setY(s[1])
            a.setYaw(s[2])
            b.setX(e[0])
            b.setY(e[1])
            b.setYaw(e[2])
            space.distance(a, b)
        ompl = time.perf_counter() - t
        print(f'OMPL DubinsStateSpace.distance called from Python (six state setters and a '
              f'distance call per pair): {1e9 * ompl / m:.1f} ns per evaluation; the batch '
              f'kernel is {ompl / m / (min(kernel) / n):.1f}x faster')

    with tempfile.TemporaryDirectory() as cache_dir:
        cold = compile_seconds(cache_dir)
        warm = compile_seconds(cache_dir)
    print(f'numba compile of the core (import + first calls): {cold:.1f} s cold, '
          f'{warm:.2f} s from cache')


if __name__ == '__main__':
    main()
