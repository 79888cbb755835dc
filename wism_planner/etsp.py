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

import numpy as np


# LKH works on integer weights: matrices are scaled so the largest finite entry is this.
_LKH_SCALE = 1e7


def solve_atsp(weights, runs: int = 1) -> np.ndarray:
    """
    Return a short tour (a permutation) of the complete graph with ``weights[i, j]``.

    Asymmetric matrices are allowed.  Weights are scaled to integers for LKH (the
    ``elkai`` package), which would otherwise truncate fractional lengths.
    """
    import elkai  # imported here: only the LKH-based sequences need it

    weights = np.asarray(weights, dtype=np.float64)
    n = len(weights)
    if n <= 3:
        return np.arange(n)
    top = float(np.max(weights))
    scale = _LKH_SCALE / top if top > 0 else 1.0
    matrix = np.rint(weights * scale).astype(np.int64)
    tour = elkai.DistanceMatrix(matrix.tolist()).solve_tsp(runs=int(runs))[:-1]
    return np.asarray(tour, dtype=np.int64)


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
