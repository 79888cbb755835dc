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
Short Euclidean TSP tours: our own anytime construction and LKH as a bounded improver.

``euclidean_tour`` builds a tour in milliseconds (a Hilbert space-filling curve order)
and improves it by 2-opt and Or-opt moves over nearest-neighbour lists until it is
locally optimal or the deadline passes; the kernels work in chunks, so the caller
polls the clock and cancellation between them.  ``etsp_sequence`` asks LKH (the
``elkai`` package, the paper's decoupled baseline uses Concorde) for a near-optimal
tour in a child process that is killed at the deadline.
"""

import functools
import importlib.util
import math
import os
import subprocess
import sys
import tempfile
import time
import warnings

import numba as nb
import numpy as np

from .budget import Deadline
from .kernel_cache import runnable

# LKH works on integer weights: matrices are scaled so the largest finite entry is this,
# and coordinates so the extent of the set is this (EUC_2D rounds to integers).
_LKH_SCALE = 1e7
# Seconds between polls of a running LKH child.
_LKH_POLL = 0.01
# LKH runs in a child process: elkai holds the GIL for the whole solve (seconds at
# n = 500), which would freeze every other thread, a ROS executor's included.  The
# child reads a TSPLIB problem and LKH parameters (separated by a NUL byte).  It starts
# without the site module (its .pth files took 56 of a bare start's 70 ms here), with
# elkai's folder (argv[1]) after PYTHONPATH's; where elkai is not found there, site runs.
_CHILD = (
    'import sys\n'
    'sys.path.append(sys.argv[1])\n'
    'try:\n'
    '    from elkai import _elkai\n'
    'except ImportError:\n'
    '    import site\n'
    '    site.main()\n'
    '    from elkai import _elkai\n'
    'params, problem = sys.stdin.read().split("\\0")\n'
    'print(" ".join(str(v - 1) for v in _elkai.solve_problem(params, problem)))\n'
)
# With a deadline, LKH's own TIME_LIMIT is this share of the time left (the rest covers
# its preprocessing and the hand-over); Euclidean sets too large for the default
# parameters in that time use Delaunay candidates without the subgradient ascent,
# which at n = 2000 takes 6 s by itself.
_LKH_SEARCH_SHARE = 0.7
_LKH_FAST_EUCLIDEAN = 'CANDIDATE_SET_TYPE = DELAUNAY\nSUBGRADIENT = NO\n'
# LKH's default parameters (subgradient ascent) take about this many seconds per pair
# of nodes (30 s at n = 2000); the fast ones are used when that would not fit.
_LKH_FULL_SECONDS_PER_PAIR = 7.5e-6
# Rows of a weight matrix written as text between deadline checks (~0.1 s at 2400
# columns).
_TEXT_ROWS = 100
# Nearest neighbours per target for the local search.
_NEIGHBOURS = 10
# Local-search move attempts per kernel call (about a millisecond).
_CHUNK_STEPS = 2000


#: What a plan without the elkai package loses, said once per process.
LKH_MISSING = ('the LKH tour needs the elkai package (pip install elkai); without it our own '
               'Euclidean tour stands in for LKH')


def lkh_available() -> bool:
    """Return whether the elkai package (LKH) can be imported."""
    return importlib.util.find_spec('elkai') is not None


@functools.cache
def _child_command() -> list:
    """Return the LKH child's command line (elkai's folder as its argument)."""
    origin = importlib.util.find_spec('elkai').origin or ''
    return [sys.executable, '-S', '-c', _CHILD, os.path.dirname(os.path.dirname(origin))]


@functools.cache
def warn_lkh_missing() -> None:
    """Warn (``RuntimeWarning``) that elkai is missing, once per process."""
    warnings.warn(LKH_MISSING, RuntimeWarning, stacklevel=3)


class LkhRun:
    """
    LKH solving a TSPLIB problem in a child process, polled by the caller.

    With a finite ``deadline`` LKH gets a share of it as its own TIME_LIMIT (which
    bounds its search, not its preprocessing), and the ``fast`` parameters when the
    default ones would not fit; the child is killed when the deadline passes or on
    :meth:`close` (use it as a context manager), so it never outlives its caller.
    """

    def __init__(self, problem: str, n: int, runs: int = 1, deadline: Deadline | None = None,
                 fast: str = ''):
        if not lkh_available():
            raise ImportError(LKH_MISSING)
        self.n = n
        self.deadline = deadline or Deadline()
        self.tour = None
        params = f'RUNS = {int(runs)}\nPROBLEM_FILE = :stdin:\n'
        if math.isfinite(self.deadline.end):
            remaining = self.deadline.remaining()
            search = max(_LKH_SEARCH_SHARE * remaining, 1e-3)
            params += f'TIME_LIMIT = {search:.3f}\n'
            if _LKH_FULL_SECONDS_PER_PAIR * n * n > _LKH_SEARCH_SHARE * remaining:
                params += fast
        # Input and output go through files: a pipe would block the caller until the
        # child (a fresh interpreter, tens of milliseconds to start) reads it.
        with tempfile.TemporaryFile() as source:
            source.write((params + '\0' + problem).encode())
            source.seek(0)
            self._out = tempfile.TemporaryFile()
            self._child = subprocess.Popen(_child_command(), stdin=source,
                                           stdout=self._out, stderr=subprocess.STDOUT)

    def __enter__(self) -> 'LkhRun':
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def poll(self):
        """Return the tour once LKH finished, else None; RuntimeError if it failed."""
        if self.tour is None and self._child is not None and self._child.poll() is not None:
            self._child = None
            self._out.seek(0)
            lines = self._out.read().decode(errors='replace').strip().splitlines() or ['']
            self._out.close()
            try:
                tour = np.array(lines[-1].split(), dtype=np.int64)
            except ValueError:
                tour = np.zeros(0, dtype=np.int64)
            if len(tour) != self.n or not np.array_equal(np.sort(tour), np.arange(self.n)):
                raise RuntimeError(f'LKH (elkai) returned no tour of {self.n} nodes: '
                                   f'{" ".join(lines)[-400:]}')
            self.tour = tour
        return self.tour

    def wait(self):
        """Return the tour, or None (the child killed) if the deadline came first."""
        while self.poll() is None:
            if self._child is None or self.deadline.expired():
                self.close()
                return None
            time.sleep(min(_LKH_POLL, max(self.deadline.remaining(), 1e-4)))
        return self.tour

    def close(self) -> None:
        """Kill the child if it still runs."""
        if self._child is not None:
            if self._child.poll() is None:
                self._child.kill()
            self._child.wait()
            self._child = None
            self._out.close()


def solve_atsp(weights, runs: int = 1, deadline: Deadline | None = None):
    """
    Return a short tour (a permutation) of the complete graph with ``weights[i, j]``.

    Asymmetric matrices are allowed.  Weights are scaled to integers for LKH (the
    ``elkai`` package), which would otherwise truncate fractional lengths.  LKH runs
    in a child process, so other threads keep running meanwhile; it is killed when
    ``deadline`` expires (or is cancelled), and None is returned then.

    :raises ImportError: if ``elkai`` is not installed.
    :raises RuntimeError: if LKH fails.
    """
    weights = np.asarray(weights, dtype=np.float64)
    n = len(weights)
    if n <= 3:
        return np.arange(n)
    top = float(np.max(weights))
    scale = _LKH_SCALE / top if top > 0 else 1.0
    matrix = np.rint(weights * scale).astype(np.int64)
    kind = 'TSP' if np.array_equal(matrix, matrix.T) else 'ATSP'
    # Writing a large matrix as text takes seconds: check the deadline between blocks.
    deadline = deadline or Deadline()
    blocks = []
    for first in range(0, n, _TEXT_ROWS):
        if deadline.expired():
            return None
        blocks.append('\n'.join(' '.join(map(str, row))
                                for row in matrix[first:first + _TEXT_ROWS].tolist()))
    rows = '\n'.join(blocks)
    problem = (f'TYPE : {kind}\nDIMENSION : {n}\nEDGE_WEIGHT_TYPE : EXPLICIT\n'
               f'EDGE_WEIGHT_FORMAT : FULL_MATRIX\nEDGE_WEIGHT_SECTION\n{rows}\nEOF\n')
    with LkhRun(problem, n, runs, deadline) as run:
        return run.wait()


def start_at_zero(tour) -> np.ndarray:
    """Return the cyclic ``tour`` rotated to start at index 0."""
    return np.roll(tour, -int(np.flatnonzero(tour == 0)[0]))


def start_etsp(points, runs: int = 1, deadline: Deadline | None = None) -> LkhRun:
    """
    Start LKH on the Euclidean TSP of ``points`` (n >= 4) in a child process.

    The coordinates are scaled so that rounding the distances to integers (EUC_2D)
    loses at most a 1e-7 relative part.  The run's tour lists indices; see
    :func:`etsp_sequence` for one starting at 0.
    """
    pts = np.asarray(points, dtype=np.float64)
    n = len(pts)
    low = pts.min(axis=0)
    extent = float(np.max(pts.max(axis=0) - low))
    scaled = (pts - low) * (_LKH_SCALE / extent if extent > 0 else 1.0)
    rows = '\n'.join(f'{i + 1} {x:.3f} {y:.3f}' for i, (x, y) in enumerate(scaled.tolist()))
    problem = (f'TYPE : TSP\nDIMENSION : {n}\nEDGE_WEIGHT_TYPE : EUC_2D\n'
               f'NODE_COORD_SECTION\n{rows}\nEOF\n')
    return LkhRun(problem, n, runs, deadline, _LKH_FAST_EUCLIDEAN)


def etsp_sequence(points, runs: int = 1, deadline: Deadline | None = None):
    """
    Return a near-optimal Euclidean TSP visiting order of ``points``, starting at 0.

    Uses LKH (the ``elkai`` package); ``runs`` is the number of LKH runs.  None if
    ``deadline`` expired (or was cancelled) first; the child is killed then.
    """
    n = len(points)
    if n <= 3:
        return np.arange(n)
    with start_etsp(points, runs, deadline) as run:
        tour = run.wait()
    return None if tour is None else start_at_zero(tour)


def hilbert_order(points) -> np.ndarray:
    """Return the visiting order of (n, 2) ``points`` along a Hilbert curve, unimproved."""
    return runnable(_hilbert_order)(np.ascontiguousarray(points, dtype=np.float64))


@nb.njit(cache=True, nogil=True, error_model='numpy')
def _hilbert_order(points):
    """Visiting order along a Hilbert curve over the bounding square (2^16 cells a side)."""
    n = points.shape[0]
    x0 = points[:, 0].min()
    y0 = points[:, 1].min()
    extent = max(points[:, 0].max() - x0, points[:, 1].max() - y0)
    side = 1 << 16
    scale = (side - 1) / extent if extent > 0.0 else 0.0
    # Float keys (exact below 2^53): their sort is the one the EA compiles already.
    keys = np.empty(n)
    for i in range(n):
        x = np.int64((points[i, 0] - x0) * scale)
        y = np.int64((points[i, 1] - y0) * scale)
        d = np.int64(0)
        s = side >> 1
        while s > 0:
            rx = 1 if (x & s) > 0 else 0
            ry = 1 if (y & s) > 0 else 0
            d += s * s * ((3 * rx) ^ ry)
            # Rotate the quadrant so the curve stays continuous.
            if ry == 0:
                if rx == 1:
                    x = s - 1 - x
                    y = s - 1 - y
                x, y = y, x
            s >>= 1
        keys[i] = d
    return np.argsort(keys, kind='mergesort')


@nb.njit(cache=True, nogil=True, error_model='numpy')
def neighbour_lists(points, k):
    """Return the ``k`` nearest other points of each point, nearest first (x sweep)."""
    n = points.shape[0]
    k = min(k, n - 1)
    # A contiguous copy: the sort compiled for the EA's fitness serves it too.
    order = np.argsort(points[:, 0].copy(), kind='mergesort')
    rank = np.empty(n, dtype=np.int64)
    for r in range(n):
        rank[order[r]] = r
    out = np.empty((n, k), dtype=np.int64)
    best_d = np.empty(k)
    best_i = np.empty(k, dtype=np.int64)
    for i in range(n):
        xi = points[i, 0]
        yi = points[i, 1]
        count = 0
        for direction in (-1, 1):
            r = rank[i] + direction
            while 0 <= r < n:
                j = order[r]
                dx = points[j, 0] - xi
                if count == k and dx * dx >= best_d[k - 1]:
                    break
                dy = points[j, 1] - yi
                dd = dx * dx + dy * dy
                if count < k or dd < best_d[k - 1]:
                    # Insertion into the sorted list of the best so far.
                    at = count if count < k else k - 1
                    while at > 0 and best_d[at - 1] > dd:
                        if at < k:
                            best_d[at] = best_d[at - 1]
                            best_i[at] = best_i[at - 1]
                        at -= 1
                    best_d[at] = dd
                    best_i[at] = j
                    if count < k:
                        count += 1
                r += direction
        for a in range(k):
            out[i, a] = best_i[a]
    return out


# Inlined: a call's reference counting of ``points`` cost more than the distance
# (exact_search's helpers say where).
@nb.njit(cache=True, nogil=True, error_model='numpy', inline='always')
def _dist(points, a, b):
    dx = points[a, 0] - points[b, 0]
    dy = points[a, 1] - points[b, 1]
    return math.sqrt(dx * dx + dy * dy)


@nb.njit(cache=True, nogil=True, error_model='numpy')
def reverse_stretch(tour, pos, i, j):
    """Reverse the cyclic stretch of positions i..j (the shorter side; same cyclic tour)."""
    n = tour.shape[0]
    inner = (j - i) % n + 1
    if 2 * inner > n:
        i, j = (j + 1) % n, (i - 1) % n
        inner = n - inner
    for _ in range(inner // 2):
        a = tour[i]
        b = tour[j]
        tour[i] = b
        pos[b] = i
        tour[j] = a
        pos[a] = j
        i = (i + 1) % n
        j = (j - 1) % n


@nb.njit(cache=True, nogil=True, error_model='numpy')
def _move_segment(tour, pos, first, length, after, flip, scratch):
    """Move the ``length`` targets from position ``first`` behind target ``after``."""
    n = tour.shape[0]
    for m in range(length):
        scratch[m] = tour[(first + m) % n]
    at = 0
    read = (first + length) % n
    # Rebuild from the target behind the segment: the rest in order, the segment after
    # ``after``.
    out = np.empty(n, dtype=np.int64)
    for _ in range(n - length):
        city = tour[read]
        out[at] = city
        at += 1
        if city == after:
            for m in range(length):
                out[at] = scratch[length - 1 - m] if flip else scratch[m]
                at += 1
        read = (read + 1) % n
    for p in range(n):
        tour[p] = out[p]
        pos[out[p]] = p


@nb.njit(cache=True, nogil=True, error_model='numpy')
def insertion_successor(tour, pos, c, first, length):
    """
    Return c's successor if the stretch at ``first..first+length-1`` can go between them.

    Returns -1 when c or its successor lies in the stretch (an Or-opt move there would
    not be one).
    """
    n = tour.shape[0]
    jc = pos[c]
    if (jc - first) % n < length:
        return -1
    cn = tour[(jc + 1) % n]
    if (pos[cn] - first) % n < length:
        return -1
    return cn


@nb.njit(cache=True, nogil=True, error_model='numpy')
def next_active(active, cursor):
    """
    Return the next target with its don't-look bit off, from ``cursor[0]`` on; or -1.

    The cursor moves past the target returned; -1 means none is active (a local
    search is at its local optimum).
    """
    n = active.shape[0]
    for _ in range(n):
        a = cursor[0]
        cursor[0] = (a + 1) % n
        if active[a]:
            return a
    return -1


@nb.njit(cache=True, nogil=True, error_model='numpy')
def _improve(points, tour, pos, neighbours, active, cursor, max_steps, scratch):
    """
    2-opt and Or-opt (segments of 1-3) moves from active targets; don't-look bits.

    Works on at most ``max_steps`` targets; returns True once no target is active
    (the tour is locally optimal).
    """
    n = tour.shape[0]
    eps = 1e-12
    for _ in range(max_steps):
        a = next_active(active, cursor)
        if a < 0:
            return True
        improved = False
        i = pos[a]
        # 2-opt, both tour directions: replace (a, succ a), (c, succ c) by (a, c), ...
        for direction in (1, -1):
            b = tour[(i + direction) % n]
            d_ab = _dist(points, a, b)
            for m in range(neighbours.shape[1]):
                c = neighbours[a, m]
                d_ac = _dist(points, a, c)
                if d_ac >= d_ab - eps:
                    break
                j = pos[c]
                d = tour[(j + direction) % n]
                if d == a or c == b:
                    continue
                gain = d_ab + _dist(points, c, d) - d_ac - _dist(points, b, d)
                if gain > eps * (1.0 + d_ab):
                    if direction == 1:
                        reverse_stretch(tour, pos, (i + 1) % n, j)
                    else:
                        reverse_stretch(tour, pos, i, (j - 1) % n)
                    for city in (a, b, c, d):
                        active[city] = True
                    improved = True
                    break
            if improved:
                break
        if not improved and n > 4:
            # Or-opt: the segment of 1-3 targets starting at a, moved between a
            # neighbour c of its ends and c's successor, in either orientation.
            for length in range(1, 4):
                if length > n - 3:
                    break
                first = i
                last = (i + length - 1) % n
                p = tour[(first - 1) % n]
                q = tour[(last + 1) % n]
                s0 = tour[first]
                s1 = tour[last]
                removal = _dist(points, p, s0) + _dist(points, s1, q) - _dist(points, p, q)
                if removal <= eps:
                    continue
                for end in range(2):
                    e = s0 if end == 0 else s1
                    for m in range(neighbours.shape[1]):
                        c = neighbours[e, m]
                        if _dist(points, e, c) >= removal:
                            break
                        cn = insertion_successor(tour, pos, c, first, length)
                        if cn < 0:
                            continue
                        base = _dist(points, c, cn)
                        keep = _dist(points, c, s0) + _dist(points, s1, cn) - base
                        turn = _dist(points, c, s1) + _dist(points, s0, cn) - base
                        insert = min(keep, turn)
                        if removal - insert > eps * (1.0 + removal):
                            _move_segment(tour, pos, first, length, c, turn < keep,
                                          scratch)
                            for city in (p, q, s0, s1, c, cn):
                                active[city] = True
                            improved = True
                            break
                    if improved:
                        break
                if improved:
                    break
        if not improved:
            active[a] = False
    return False


def euclidean_tour(points, deadline: Deadline | None = None) -> np.ndarray:
    """
    Return a short Euclidean TSP visiting order of ``points``, starting at 0.

    A Hilbert curve order improved by 2-opt and Or-opt to a local optimum, or until
    ``deadline`` expires (the order is valid at every moment).
    """
    pts = np.ascontiguousarray(points, dtype=np.float64)
    n = len(pts)
    if n <= 3:
        return np.arange(n)
    tour = hilbert_order(pts)
    if n > 4:
        pos = np.empty(n, dtype=np.int64)
        pos[tour] = np.arange(n)
        neighbours = runnable(neighbour_lists)(pts, _NEIGHBOURS)
        active = np.ones(n, dtype=np.bool_)
        cursor = np.zeros(1, dtype=np.int64)
        scratch = np.empty(3, dtype=np.int64)
        improve = runnable(_improve)
        while not (deadline is not None and deadline.expired()):
            if improve(pts, tour, pos, neighbours, active, cursor, _CHUNK_STEPS, scratch):
                break
    return start_at_zero(tour)
