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


"""Near-optimal Euclidean TSP tours (the paper's decoupled baseline sequence), via LKH."""

import importlib.util
import io
import subprocess
import sys

import numpy as np


# LKH works on integer weights: matrices are scaled so the largest finite entry is this.
_LKH_SCALE = 1e7
# LKH runs in a child process: elkai holds the GIL for the whole solve (seconds at
# n = 500), which would freeze every other thread, a ROS executor's included.
_CHILD = (
    'import sys\n'
    'import elkai\n'
    'rows = [[int(v) for v in line.split()] for line in sys.stdin.read().splitlines() if line]\n'
    'tour = elkai.DistanceMatrix(rows).solve_tsp(runs=int(sys.argv[1]))[:-1]\n'
    'print(" ".join(str(v) for v in tour))\n'
)


def solve_atsp(weights, runs: int = 1) -> np.ndarray:
    """
    Return a short tour (a permutation) of the complete graph with ``weights[i, j]``.

    Asymmetric matrices are allowed.  Weights are scaled to integers for LKH (the
    ``elkai`` package), which would otherwise truncate fractional lengths.  LKH runs
    in a child process, so other threads keep running meanwhile.

    :raises ImportError: if ``elkai`` is not installed.
    :raises RuntimeError: if LKH fails.
    """
    weights = np.asarray(weights, dtype=np.float64)
    n = len(weights)
    if n <= 3:
        return np.arange(n)
    if importlib.util.find_spec('elkai') is None:
        raise ImportError('the Euclidean TSP tour needs LKH from the elkai package: '
                          'pip install elkai')
    top = float(np.max(weights))
    scale = _LKH_SCALE / top if top > 0 else 1.0
    matrix = np.rint(weights * scale).astype(np.int64)
    text = io.StringIO()
    np.savetxt(text, matrix, fmt='%d')
    child = subprocess.run([sys.executable, '-c', _CHILD, str(int(runs))],
                           input=text.getvalue(), capture_output=True, text=True, check=False)
    if child.returncode != 0:
        raise RuntimeError(f'LKH (elkai) failed: {child.stderr.strip()[-400:]}')
    tour = np.array(child.stdout.split(), dtype=np.int64)
    if len(tour) != n or not np.array_equal(np.sort(tour), np.arange(n)):
        raise RuntimeError(f'LKH (elkai) returned no tour of {n} nodes')
    return tour


def etsp_sequence(points, runs: int = 1) -> np.ndarray:
    """
    Return a near-optimal Euclidean TSP visiting order of ``points``, starting at 0.

    Uses LKH (the ``elkai`` package) on the Euclidean distance matrix; ``runs`` is the
    number of LKH runs (more is slower and rarely better).
    """
    pts = np.asarray(points, dtype=np.float64)
    n = len(pts)
    if n <= 3:
        return np.arange(n)
    distances = np.hypot(*(pts[:, None, :] - pts[None, :, :]).transpose(2, 0, 1))
    tour = solve_atsp(distances, runs)
    return np.roll(tour, -int(np.flatnonzero(tour == 0)[0]))
