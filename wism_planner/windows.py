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
Windowed tour costs (section V-A of the paper).

A window of size w is w + 1 consecutive locations of a cyclic sequence; there are n of
them, one starting at every position.  With the open-DTP cost C̄ of each window,
C̃_w(Σ) = (1/w) Σ_i C̄(Σ_{w,i}) (eq. 9) estimates the closed DTP cost, and is a lower
bound on it when each C̄ is (eq. 10).  ``WindowedIris`` evaluates it with open IRIS
(the paper's WIRIS evaluator) and caches every window's cost.
"""

import numba as nb
import numpy as np

from .dtp import solve_dtp
from .dubins import check_turning_radius
from .validation import check_integer, check_points, check_sequence


def windows(sequence, window_size: int = 3) -> np.ndarray:
    """
    Return the n cyclic windows of ``sequence``: row i is (σ_i, ..., σ_{i+w}).

    :raises ValueError: unless ``window_size`` >= 1 and the sequence has >= 2 entries.
    """
    seq = np.asarray(sequence, dtype=np.int64)
    if seq.ndim != 1 or len(seq) < 2:
        raise ValueError('sequence must be 1-D with at least 2 locations')
    check_integer(window_size, 'window_size')
    n = len(seq)
    index = (np.arange(n)[:, None] + np.arange(int(window_size) + 1)[None, :]) % n
    return seq[index]


# Inlined into the surrogate's table, which calls it for every cached window: a call
# there cost 20 % of the cached tour rate (140 k against 169 k tours/s at n = 100).
@nb.njit(cache=True, nogil=True, error_model='numpy', inline='always')
def canonical_window(idx):
    """
    Turn the window ``idx`` in place to the smaller (lexicographically) of it and its reverse.

    Reversing a Dubins path and turning every heading by pi gives a forward path of
    the same length, so a window and its reverse have the same open-DTP cost and
    share one cache entry (here and in the surrogate's table).
    """
    m = idx.shape[0]
    for j in range(m):
        a = idx[j]
        b = idx[m - 1 - j]
        if a != b:
            if b < a:
                for k in range(m // 2):
                    t = idx[k]
                    idx[k] = idx[m - 1 - k]
                    idx[m - 1 - k] = t
            break


def window_key(window) -> tuple:
    """Return the cache key of a window: the same for the window and its reverse."""
    idx = np.array(window, dtype=np.int64)
    canonical_window(idx)
    return tuple(int(i) for i in idx)


class WindowedIris:
    """
    The windowed cost C̃_w of sequences over one target set, by open IRIS per window.

    Window costs and their lower bounds are cached by location indices (a window and
    its reverse share an entry), so re-evaluating similar sequences is cheap; beyond
    ``max_cached`` entries the oldest ones are dropped.
    """

    def __init__(self, points, turning_radius: float = 1.0, window_size: int = 3,
                 k_max: int = 16, gap_tolerance: float = 0.0, max_cached: int = 1 << 20):
        self.points = check_points(points).copy()
        if len(self.points) < 2:
            raise ValueError('points must hold at least 2 locations')
        self.turning_radius = check_turning_radius(turning_radius)
        self.window_size = int(window_size)
        windows([0, 1], self.window_size)  # validates the window size
        self.k_max = k_max
        self.gap_tolerance = gap_tolerance
        self.max_cached = check_integer(max_cached, 'max_cached')
        self._cache = {}

    def window_cost(self, window) -> tuple:
        """Return (open-DTP cost, its lower bound) of one window, in metres."""
        key = window_key(window)
        hit = self._cache.get(key)
        if hit is None:
            solution = solve_dtp(self.points[list(key)], np.arange(len(key)),
                                 turning_radius=self.turning_radius, closed=False,
                                 k_max=self.k_max, gap_tolerance=self.gap_tolerance)
            hit = (solution.cost, solution.lower_bound)
            if len(self._cache) >= self.max_cached:
                # Dicts keep insertion order: drop the oldest entry.
                del self._cache[next(iter(self._cache))]
            self._cache[key] = hit
        return hit

    def tour_estimate(self, sequence) -> float:
        """Return C̃_w(sequence) (eq. 9) with open-IRIS window costs, in metres."""
        seq = check_sequence(sequence, len(self.points))
        return sum(self.window_cost(w)[0] for w in windows(seq, self.window_size)) \
            / self.window_size

    def tour_lower_bound(self, sequence) -> float:
        """Return (1/w) Σ of the windows' open-DTP lower bounds: <= the closed DTP (eq. 10)."""
        seq = check_sequence(sequence, len(self.points))
        return sum(self.window_cost(w)[1] for w in windows(seq, self.window_size)) \
            / self.window_size

    @property
    def cached_windows(self) -> int:
        """How many distinct windows have been solved."""
        return len(self._cache)
