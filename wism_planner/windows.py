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
Windowed tour costs (section V-A of the paper) and the window-cost table.

A window of size w is w + 1 consecutive locations of a cyclic sequence; there are n of
them, one starting at every position.  With the open-DTP cost C̄ of each window,
C̃_w(Σ) = (1/w) Σ_i C̄(Σ_{w,i}) (eq. 9) estimates the closed DTP cost, and is a lower
bound on it when each C̄ is (eq. 10).  ``WindowedIris`` evaluates it with open IRIS
(the paper's WIRIS evaluator), all in numba: windows are keyed by their location
indices in canonical orientation and their costs kept in a fixed-size table, the one
the surrogate (``surrogate.TourEstimator``) caches its predictions in.
"""

import math

import numba as nb
import numpy as np

from .dtp import free_intervals, iris_kernel, IrisParameters
from .dubins import check_turning_radius
from .threads import ThreadTeam
from .validation import check_integer, check_points, check_sequence

# Fibonacci hashing constant (2^64 / golden ratio) for the window-cost table.
_HASH_MULTIPLIER = np.uint64(0x9E3779B97F4A7C15)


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


# The key and the table lookup are inlined into the surrogate's window evaluations: a
# call passes its arrays with atomic reference counting, which took longer than the
# work (benchmarks/surrogate.py at n = 100, fresh caches, side by side: a cached window
# 0.0754 us, 0.0348 us inlined; the EA 331 k evaluations/s, 573 k inlined).
@nb.njit(cache=True, nogil=True, error_model='numpy', inline='always')
def canonical_key(idx, n):
    """Turn window ``idx`` (of targets below ``n``) to canonical orientation; its key."""
    m = idx.shape[0]
    canonical_window(idx)
    key = 0
    for j in range(m):
        key = key * n + idx[j]
    return key


@nb.njit(cache=True, nogil=True, error_model='numpy', inline='always')
def window_key_kernel(sequence, start, idx):
    """Fill ``idx`` with the window at ``start`` in canonical orientation; return its key."""
    m = idx.shape[0]
    n = sequence.shape[0]
    at = start
    for j in range(m):
        idx[j] = sequence[at]
        at += 1
        if at == n:
            at = 0
    return canonical_key(idx, n)


def keys_fit(n: int, window_size: int) -> bool:
    """Return whether windows of ``window_size`` + 1 of ``n`` targets fit a cache key."""
    return (window_size + 1) * math.log2(max(n, 2)) < 62


def check_key_range(n: int, window_size: int) -> None:
    """Raise ValueError unless windows of ``window_size`` + 1 of ``n`` targets fit a key."""
    if not keys_fit(n, window_size):
        most = math.ceil(2.0 ** (62 / (window_size + 1))) - 1
        raise ValueError(f'{n} targets are too many for the windowed surrogate (windows of '
                         f'{window_size + 1} as cache keys: at most {most}); method awism-ea '
                         'or baseline plans them')


def new_table(cache_size: int, dtype=np.float64, name: str = 'cache_size') -> tuple:
    """
    Return an empty window-cost table (keys, values, stats) of about ``cache_size`` slots.

    Slots come in pairs chosen by a hash of the key (the slot count is rounded up to
    a power of two, at least 4); a new window evicts the less recently used entry of
    its pair.  ``stats`` holds hits, misses and the hash shift.

    :raises ValueError: naming ``name`` unless ``cache_size`` is an integer >= 1.
    """
    check_integer(cache_size, name)
    if cache_size < 1:
        raise ValueError(f'{name} must be at least 1; got {cache_size}')
    # Buckets of two slots; the hash picks one of 2^bits buckets.
    bits = max(1, int(math.ceil(math.log2(int(cache_size)))) - 1)
    return (np.full(2 << bits, -1, dtype=np.int64), np.zeros(2 << bits, dtype=dtype),
            np.array([0, 0, 64 - bits], dtype=np.int64))


@nb.njit(cache=True, nogil=True, error_model='numpy', inline='always')
def _bucket(key, shift):
    """Return the first slot of ``key``'s bucket (Fibonacci hashing, 2^(64 - shift) buckets)."""
    return np.int64((np.uint64(key) * _HASH_MULTIPLIER) >> np.uint64(shift)) * 2


@nb.njit(cache=True, nogil=True, error_model='numpy', inline='always')
def lookup(keys, values, stats, key):
    """
    Return the bucket's first slot and whether ``key`` is cached, moved to that slot.

    Buckets hold two slots, the most recently used first; on a miss the first entry
    moves to the second slot (evicting it) and the caller fills the first.
    """
    first = _bucket(key, stats[2])
    if keys[first] == key:
        stats[0] += 1
        return first, True
    second = first + 1
    hit = keys[second] == key
    cost = values[second]
    keys[second] = keys[first]
    values[second] = values[first]
    if hit:
        stats[0] += 1
        keys[first] = key
        values[first] = cost
    else:
        stats[1] += 1
    return first, hit


@nb.njit(cache=True, nogil=True, error_model='numpy')
def _open_iris(window, k_max, gap_tolerance):
    """Open-DTP cost + 1j * its lower bound of ``window`` (unit radius), by IRIS."""
    # bool() and a new array: a literal False, or a global array (read-only in a kernel),
    # would make numba compile IRIS's whole chain a second time (15 s of a cold start).
    cost, lower = iris_kernel(window, bool(False), k_max, gap_tolerance, np.empty(0),
                              free_intervals(window.shape[0]), np.inf, np.inf)[:2]
    return complex(cost, min(lower, cost))


@nb.njit(cache=True, nogil=True, error_model='numpy')
def open_costs(windows_xy, k_max, gap_tolerance, out):
    """Fill ``out`` with cost + 1j * lower bound of each (m, 2) window (unit radius)."""
    for b in range(windows_xy.shape[0]):
        out[b] = _open_iris(np.ascontiguousarray(windows_xy[b]), k_max, gap_tolerance)


@nb.njit(cache=True, nogil=True, error_model='numpy')
def _cached_window(pts, idx, key, table, window, k_max, gap_tolerance):
    """Cost + 1j * lower bound of the canonical window ``idx``, from the table or solved."""
    keys, values, stats = table
    slot, hit = lookup(keys, values, stats, key)
    if not hit:
        for j in range(idx.shape[0]):
            window[j, 0] = pts[idx[j], 0]
            window[j, 1] = pts[idx[j], 1]
        keys[slot] = key
        values[slot] = _open_iris(window, k_max, gap_tolerance)
    return values[slot]


@nb.njit(cache=True, nogil=True, error_model='numpy')
def _iris_estimate(pts, sequence, table, idx, window, k_max, gap_tolerance):
    """Σ_i (C̄ + 1j * lower bound) of the windows of ``sequence``, / w (eq. 9, eq. 10)."""
    total = 0j
    for i in range(sequence.shape[0]):
        key = window_key_kernel(sequence, i, idx)
        total += _cached_window(pts, idx, key, table, window, k_max, gap_tolerance)
    return total / (idx.shape[0] - 1)


@nb.njit(cache=True, nogil=True, error_model='numpy')
def _fresh_windows(pts, sequences, table, idx):
    """
    Return the keys and positions (m, w + 1, 2) of the distinct uncached windows of rows.

    Windows in canonical orientation, sorted by key.
    """
    keys = table[0]
    shift = table[2][2]
    rows, n = sequences.shape
    found = np.empty(rows * n, dtype=np.int64)
    where = np.empty(rows * n, dtype=np.int64)
    m = 0
    for r in range(rows):
        for i in range(n):
            key = window_key_kernel(sequences[r], i, idx)
            first = _bucket(key, shift)
            if keys[first] != key and keys[first + 1] != key:
                found[m] = key
                where[m] = r * n + i
                m += 1
    order = np.argsort(found[:m], kind='mergesort')
    fresh_keys = np.empty(m, dtype=np.int64)
    fresh = np.empty((m, idx.shape[0], 2))
    count = 0
    for a in range(m):
        key = found[order[a]]
        if count > 0 and fresh_keys[count - 1] == key:
            continue
        fresh_keys[count] = key
        r, i = divmod(where[order[a]], n)
        window_key_kernel(sequences[r], i, idx)
        for j in range(idx.shape[0]):
            fresh[count, j, 0] = pts[idx[j], 0]
            fresh[count, j, 1] = pts[idx[j], 1]
        count += 1
    return fresh_keys[:count], fresh[:count]


@nb.njit(cache=True, nogil=True, error_model='numpy')
def _iris_estimates(pts, sequences, table, idx, window, k_max, gap_tolerance, fresh_keys,
                    fresh_values, out):
    """Store the solved windows, then fill ``out`` with each row's :func:`_iris_estimate`."""
    keys, values, stats = table
    for b in range(fresh_keys.shape[0]):
        slot, hit = lookup(keys, values, stats, fresh_keys[b])
        keys[slot] = fresh_keys[b]
        values[slot] = fresh_values[b]
    for r in range(sequences.shape[0]):
        out[r] = _iris_estimate(pts, sequences[r], table, idx, window, k_max, gap_tolerance)


class WindowedIris:
    """
    The windowed cost C̃_w of sequences over one target set, by open IRIS per window.

    :param points: (n, 2) target positions in metres, n >= 2.
    :param turning_radius: minimum turning radius ρ in metres.
    :param window_size: w, locations per window minus one.
    :param k_max: IRIS's finest heading resolution per window.
    :param gap_tolerance: IRIS's gap per window (0: refine to ``k_max``).
    :param max_cached: slots of the window table (see :func:`new_table`): each window's
        cost and lower bound are kept, a window and its reverse sharing an entry, so
        re-evaluating similar sequences is cheap.
    :param threads: threads that solve the new windows of a :meth:`tour_estimates`
        batch; pool threads end on :meth:`close` or with a ``with`` block.
    """

    def __init__(self, points, turning_radius: float = 1.0, window_size: int = 3,
                 k_max: int = 16, gap_tolerance: float = 0.0, max_cached: int = 1 << 20,
                 threads: int = 1):
        self.points = check_points(points).copy()
        if len(self.points) < 2:
            raise ValueError('points must hold at least 2 locations')
        self.turning_radius = check_turning_radius(turning_radius)
        self.window_size = int(window_size)
        windows([0, 1], self.window_size)  # validates the window size
        check_key_range(len(self.points), self.window_size)
        iris = IrisParameters(k_max=k_max, gap_tolerance=gap_tolerance)
        self.k_max, self.gap_tolerance = int(iris.k_max), float(iris.gap_tolerance)
        self._unit_points = np.ascontiguousarray(self.points / self.turning_radius)
        self._table = new_table(max_cached, np.complex128, 'max_cached')
        self._idx = np.zeros(self.window_size + 1, dtype=np.int64)
        self._window = np.zeros((self.window_size + 1, 2))
        self._team = ThreadTeam(threads)

    def window_cost(self, window) -> tuple:
        """Return (open-DTP cost, its lower bound) of one window, in metres."""
        idx = np.asarray(window)
        n = len(self.points)
        if idx.shape != (self.window_size + 1,) or idx.dtype.kind not in 'iu' or \
                np.any(idx < 0) or np.any(idx >= n):
            raise ValueError(f'window must hold {self.window_size + 1} indices below {n}; '
                             f'got {window!r}')
        idx = idx.astype(np.int64)
        key = canonical_key(idx, n)
        value = _cached_window(self._unit_points, idx, key, self._table, self._window,
                               self.k_max, self.gap_tolerance) * self.turning_radius
        return float(value.real), float(value.imag)

    def _estimate(self, sequence) -> complex:
        seq = check_sequence(sequence, len(self.points))
        return _iris_estimate(self._unit_points, seq, self._table, self._idx, self._window,
                              self.k_max, self.gap_tolerance) * self.turning_radius

    def tour_estimate(self, sequence) -> float:
        """Return C̃_w(sequence) (eq. 9) with open-IRIS window costs, in metres."""
        return float(self._estimate(sequence).real)

    def tour_estimates(self, sequences) -> np.ndarray:
        """
        Return C̃_w (eq. 9) of each row of ``sequences`` (m, n), in metres.

        The batch's distinct new windows are solved first, split over the threads;
        the estimates equal :meth:`tour_estimate`'s row by row.
        """
        rows = np.asarray(sequences)
        n = len(self.points)
        if rows.ndim != 2 or rows.shape[1] != n:
            raise ValueError(f'sequences must be an (m, {n}) array of sequences; got shape '
                             f'{rows.shape}')
        rows = np.stack([check_sequence(row, n) for row in rows]) if len(rows) else \
            np.zeros((0, n), dtype=np.int64)
        fresh_keys, fresh = _fresh_windows(self._unit_points, rows, self._table, self._idx)
        values = np.empty(len(fresh_keys), dtype=np.complex128)

        def solve(start, stop):
            open_costs(fresh[start:stop], self.k_max, self.gap_tolerance, values[start:stop])

        self._team.run(solve, len(fresh_keys))
        out = np.empty(len(rows), dtype=np.complex128)
        _iris_estimates(self._unit_points, rows, self._table, self._idx, self._window,
                        self.k_max, self.gap_tolerance, fresh_keys, values, out)
        return out.real * self.turning_radius

    def close(self) -> None:
        """End the pool threads of :meth:`tour_estimates` (it starts them again if called)."""
        self._team.close()

    def __enter__(self) -> 'WindowedIris':
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def tour_lower_bound(self, sequence) -> float:
        """Return (1/w) Σ of the windows' open-DTP lower bounds: <= the closed DTP (eq. 10)."""
        return float(self._estimate(sequence).imag)

    @property
    def cached_windows(self) -> int:
        """How many distinct windows are in the table."""
        return int(np.count_nonzero(self._table[0] >= 0))
