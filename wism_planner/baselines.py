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
The paper's baselines: decoupled sequences with fixed or sampled headings.

- :func:`alternating_headings`: the Alternating Algorithm of Savla et al. on a
  given sequence: every other leg is a straight segment, the rest are Dubins
  maneuvers between those headings.
- :func:`bisector_headings`: headings along the chords, the incumbent's first.
- :func:`sampled_tour`: the sampling-based transformation (SA_k): k headings per
  location, the generalized TSP over the (n k) states, reduced to an asymmetric
  TSP by the Noon-Bean transformation and solved by LKH.
"""

import math

import numpy as np

from .budget import Deadline
from .dubins import check_turning_radius, dubins_lengths, TWO_PI
from .etsp import solve_atsp
from .validation import check_integer, check_points

# SA's arc matrix: at most this many arcs (0.8 GB of float64), and at least this many
# seconds per arc to build and hand it to LKH, or it is not attempted.
_MAX_ARCS = 10 ** 8
_SECONDS_PER_ARC = 1e-7
# Arcs per block of the matrix computation, between deadline checks.
_BLOCK_ARCS = 250_000
# Noon-Bean weights: arcs scaled to at most this, M added to inter-cluster arcs.
_ARC_SCALE = 1e5


def tour_length(points, sequence, headings, turning_radius: float) -> float:
    """Length (m) of the closed Dubins tour with the given headings (sequence order)."""
    pts = np.asarray(points, dtype=np.float64)[np.asarray(sequence)]
    h = np.asarray(headings, dtype=np.float64)
    starts = np.column_stack([pts, h])
    ends = np.roll(starts, -1, axis=0)
    return float(dubins_lengths(starts, ends, turning_radius).sum())


def alternating_headings(points, sequence) -> np.ndarray:
    """
    Headings (rad, sequence order) of the Alternating Algorithm on ``sequence``.

    Legs 0-1, 2-3, ... are driven straight: both ends take the leg's direction.  With
    an odd number of locations the last one points at the first.
    """
    pts = check_points(points)[np.asarray(sequence)]
    n = len(pts)
    headings = np.zeros(n)
    for i in range(0, n - 1, 2):
        dx, dy = pts[i + 1] - pts[i]
        headings[i] = headings[i + 1] = math.atan2(dy, dx) % TWO_PI
    if n % 2 == 1 and n > 1:
        dx, dy = pts[0] - pts[-1]
        headings[-1] = math.atan2(dy, dx) % TWO_PI
    return headings


def bisector_headings(points, sequence) -> np.ndarray:
    """
    Headings (rad, sequence order) parallel to the chord from predecessor to successor.

    A valid tour in O(n), before any heading search.
    """
    pts = np.asarray(points, dtype=np.float64)[np.asarray(sequence)]
    chord = np.roll(pts, -1, axis=0) - np.roll(pts, 1, axis=0)
    return np.mod(np.arctan2(chord[:, 1], chord[:, 0]), TWO_PI)


def sampled_tour(points, samples: int, turning_radius: float = 1.0, runs: int = 1,
                 deadline: Deadline | None = None):
    """
    SA_k: the best tour over ``samples`` equally spaced headings per location.

    Returns (sequence starting at 0, headings in sequence order, length in m), or None
    when ``deadline`` expires first or the (n samples)^2 arc matrix would exceed
    about 0.8 GB (LKH is killed then).
    :raises ValueError: unless ``samples`` >= 1 and there are >= 2 points.
    """
    pts = check_points(points)
    r = check_turning_radius(turning_radius)
    check_integer(samples, 'samples')
    n, k = len(pts), int(samples)
    if n < 2:
        raise ValueError('sampled_tour needs at least 2 points')
    m = n * k
    deadline = deadline or Deadline()
    if m * m > _MAX_ARCS or deadline.remaining() < _SECONDS_PER_ARC * m * m:
        return None
    angles = TWO_PI * np.arange(k) / k
    states = np.column_stack([np.repeat(pts, k, axis=0), np.tile(angles, n)])
    # Row blocks of the arc matrix, with a deadline check between them (~10 ms each).
    cost = np.empty((m, m))
    block = max(1, _BLOCK_ARCS // m)
    for first in range(0, m, block):
        if deadline.expired():
            return None
        rows = states[first:first + block]
        cost[first:first + block] = dubins_lengths(
            np.repeat(rows, m, axis=0), np.tile(states, (len(rows), 1)), r).reshape(-1, m)
    cluster = np.arange(m) // k
    # Noon-Bean: a zero-cost cycle through each cluster's states; an arc leaving state
    # j of a cluster costs what the GTSP arc from the next state of its cycle does, + M.
    nxt = cluster * k + (np.arange(m) % k + 1) % k
    scale = _ARC_SCALE / max(float(cost.max()), 1e-12)
    big_m = _ARC_SCALE * (n + 1)
    weights = np.where(cluster[:, None] == cluster[None, :], 2.0 * big_m * n,
                       np.rint(cost[nxt] * scale) + big_m)
    if k > 1:
        weights[np.arange(m), nxt] = 0.0
    order = None if deadline.expired() else solve_atsp(weights, runs, deadline)
    if order is None:
        return None
    # Each cluster is entered at its chosen state and left after its cycle.
    chosen = []
    for pos, state in enumerate(order):
        previous = order[pos - 1]
        if cluster[previous] != cluster[state] or k == 1:
            chosen.append(state)
    chosen = np.array(chosen)
    sequence = cluster[chosen]
    if len(sequence) != n or len(set(sequence.tolist())) != n:
        raise RuntimeError('the ATSP tour does not visit every cluster contiguously')
    start = int(np.flatnonzero(sequence == 0)[0])
    sequence = np.roll(sequence, -start)
    headings = angles[np.roll(chosen, -start) % k]
    return sequence, headings, tour_length(pts, sequence, headings, r)
