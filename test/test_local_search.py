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


"""2-opt on the surrogate, against full recomputation of the estimate (eq. 9)."""

import numpy as np
import pytest

from wism_planner.budget import Deadline
from wism_planner.etsp import neighbour_lists
from wism_planner.instances import clustered_instance, random_instance
from wism_planner.local_search import _two_opt_delta, surrogate_two_opt
from wism_planner.surrogate import TourEstimator


def reversed_stretch(sequence, i, j):
    """Return the cyclic sequence with positions i+1..j reversed (by indexing)."""
    n = len(sequence)
    positions = [(i + 1 + k) % n for k in range((j - i) % n)]
    out = np.array(sequence)
    out[positions] = np.asarray(sequence)[positions[::-1]]
    return out


@pytest.mark.parametrize('n', [14, 15, 40, 200])
def test_the_move_delta_is_the_change_of_the_whole_estimate(n):
    """Every (i, j), short stretches and complements included, matches a full recount."""
    points = random_instance(n, 1.0, seed=n)
    estimator = TourEstimator(points, turning_radius=1.0)
    sequence = np.random.default_rng(n).permutation(n)
    pts, model, cache, work = estimator.kernel_arguments()
    w = estimator.window_size
    old = np.empty(4 * w + 2, dtype=np.int64)
    new = np.empty(4 * w + 2, dtype=np.int64)
    before = estimator.tour_estimate(sequence)
    pairs = [(i, j) for i in range(n) for j in range(n)] if n <= 40 else \
        [tuple(p) for p in np.random.default_rng(0).integers(0, n, (400, 2))]
    for i, j in pairs:
        delta = _two_opt_delta(pts, sequence, i, j, w, model, cache, work, old, new)
        after = estimator.tour_estimate(reversed_stretch(sequence, i, j))
        # tour_estimate divides the window sum by w (eq. 9).
        assert delta / w == pytest.approx(after - before, abs=1e-9 * before)


@pytest.mark.parametrize('points', [random_instance(60, 1.0, seed=1),
                                    random_instance(60, 10.0, seed=2),
                                    clustered_instance(6, 10, spacing=0.05, seed=3)])
def test_two_opt_reaches_a_local_optimum_of_the_estimate(points):
    """A permutation from 0, a lower estimate, and no improving move among the candidates."""
    n = len(points)
    estimator = TourEstimator(points, turning_radius=1.0)
    start = np.random.default_rng(4).permutation(n)
    result = surrogate_two_opt(estimator, start)
    assert sorted(result) == list(range(n)) and result[0] == 0
    value = estimator.tour_estimate(result)
    assert value < estimator.tour_estimate(start)
    # Local optimality, checked by full recomputation: making any candidate neighbour
    # the successor or the predecessor of a target does not lower the estimate.
    pos = np.empty(n, dtype=np.int64)
    pos[result] = np.arange(n)
    for a, candidates in enumerate(neighbour_lists(np.ascontiguousarray(points), 8)):
        for c in candidates:
            i, j = pos[a], pos[c]
            for first, last in ((i, j), ((j - 1) % n, (i - 1) % n)):
                moved = estimator.tour_estimate(reversed_stretch(result, first, last))
                assert moved >= value - 1e-9 * value


def test_small_sets_and_an_expired_deadline_return_the_sequence():
    """Fewer than 4 w + 2 targets, or no time: the input order, from 0."""
    estimator = TourEstimator(random_instance(8, 1.0, seed=5), turning_radius=1.0)
    np.testing.assert_array_equal(surrogate_two_opt(estimator, [3, 1, 0, 2, 7, 5, 4, 6]),
                                  [0, 2, 7, 5, 4, 6, 3, 1])
    big = TourEstimator(random_instance(300, 1.0, seed=6), turning_radius=1.0)
    start = np.random.default_rng(7).permutation(300)
    result = surrogate_two_opt(big, start, Deadline(1e-9))
    assert sorted(result) == list(range(300))
    assert big.tour_estimate(result) == pytest.approx(big.tour_estimate(start))
