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
    import elkai  # imported here: only this baseline needs LKH

    distances = np.hypot(*(pts[:, None, :] - pts[None, :, :]).transpose(2, 0, 1))
    tour = elkai.DistanceMatrix(distances.tolist()).solve_tsp(runs=int(runs))[:-1]
    tour = np.asarray(tour, dtype=np.int64)
    return np.roll(tour, -int(np.flatnonzero(tour == 0)[0]))
