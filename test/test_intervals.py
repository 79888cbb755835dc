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


import math

import numpy as np
import pytest

from wism_planner.dubins import dubins_length, dubins_lengths
from wism_planner.intervals import dip_length, reach_length

TWO_PI = 2 * math.pi


def grid_minimum(p1, interval1, p2, interval2, turning_radius, k=256):
    """Minimum Dubins length over a k x k grid of headings inside both intervals."""
    h1 = interval1[0] + np.linspace(0.0, interval1[1], k)
    h2 = interval2[0] + np.linspace(0.0, interval2[1], k)
    g1, g2 = (g.ravel() for g in np.meshgrid(h1, h2))
    starts = np.column_stack([np.full(g1.size, p1[0]), np.full(g1.size, p1[1]), g1])
    ends = np.column_stack([np.full(g2.size, p2[0]), np.full(g2.size, p2[1]), g2])
    return dubins_lengths(starts, ends, turning_radius).min()


def random_cases(count, seed):
    rng = np.random.default_rng(seed)
    for _ in range(count):
        r = rng.choice([0.5, 1.0, 2.0])
        p1 = rng.normal(size=2) * rng.choice([0.5, 1.5, 4.0]) * r
        p2 = rng.normal(size=2) * rng.choice([0.5, 1.5, 4.0]) * r
        widths = rng.uniform(0, TWO_PI, 2) * rng.choice([1.0, 0.1, 0.01], 2)
        yield p1, (rng.uniform(-7, 7), widths[0]), p2, (rng.uniform(-7, 7), widths[1]), r


@pytest.mark.parametrize('seed', range(4))
def test_dip_is_a_tight_lower_bound(seed):
    """DIP <= the 256 x 256 heading-grid minimum and within 1e-4 relative of it."""
    for p1, i1, p2, i2, r in random_cases(60, seed):
        length, _, _ = dip_length(p1, i1, p2, i2, r)
        reference = grid_minimum(p1, i1, p2, i2, r)
        assert length <= reference + 1e-9 * reference
        assert (reference - length) / reference <= 1e-4


@pytest.mark.parametrize('seed', range(2))
def test_reach_length_is_the_shortest_path_to_a_point(seed):
    """
    The length to a point at any heading: the minimum over 4096 arrival headings.

    Points near the start (inside its turning circles, coincident) included.
    """
    rng = np.random.default_rng(seed)
    arrivals = np.linspace(0.0, TWO_PI, 4096, endpoint=False)
    for _ in range(60):
        p1 = rng.normal(size=2)
        p2 = p1 + rng.normal(size=2) * rng.choice([0.01, 0.5, 1.5, 4.0])
        h = rng.uniform(-7, 7)
        starts = np.tile((*p1, h), (arrivals.size, 1))
        ends = np.column_stack([np.full(arrivals.size, p2[0]), np.full(arrivals.size, p2[1]),
                                arrivals])
        reference = dubins_lengths(starts, ends, 1.0).min()
        length = reach_length(p1[0], p1[1], h, p2[0], p2[1])
        assert length <= reference + 1e-9
        assert reference - length <= 1e-5 * max(reference, 1.0)


@pytest.mark.parametrize('seed', range(2))
def test_dip_headings_realise_its_length(seed):
    """The returned headings lie in their intervals and their Dubins path has the DIP length."""
    for p1, i1, p2, i2, r in random_cases(200, 10 + seed):
        length, h1, h2 = dip_length(p1, i1, p2, i2, r)
        for h, (start, width) in ((h1, i1), (h2, i2)):
            assert (h - start) % TWO_PI <= width + 1e-8
        realised = dubins_length((*p1, h1), (*p2, h2), r)
        assert realised == pytest.approx(length, rel=1e-9, abs=1e-9)


def test_zero_width_is_dubins():
    """Zero-width intervals reproduce the plain Dubins maneuver."""
    rng = np.random.default_rng(7)
    for _ in range(300):
        p1, p2 = rng.normal(size=(2, 2)) * 2
        h1, h2 = rng.uniform(-7, 7, 2)
        expected = dubins_length((*p1, h1), (*p2, h2), 1.3)
        length = dip_length(p1, (h1, 0.0), p2, (h2, 0.0), 1.3)[0]
        assert length == pytest.approx(expected, abs=1e-9)


def test_full_circle_is_euclidean():
    """Full-circle intervals give the Euclidean distance."""
    rng = np.random.default_rng(8)
    for _ in range(100):
        p1, p2 = rng.normal(size=(2, 2)) * 3
        length, h1, h2 = dip_length(p1, (0.0, TWO_PI), p2, (1.0, TWO_PI), 0.8)
        assert length == pytest.approx(np.hypot(*(p2 - p1)), abs=1e-12)
        assert h1 == pytest.approx(h2)


def test_coincident_points():
    """Coincident points cost 0 when the intervals share a heading, a loop otherwise."""
    assert dip_length((1, 1), (0.0, 1.0), (1, 1), (0.5, 1.0))[0] == 0.0
    disjoint = dip_length((1, 1), (0.0, 0.5), (1, 1), (3.0, 0.5), 2.0)[0]
    assert disjoint == pytest.approx(grid_minimum((1, 1), (0.0, 0.5), (1, 1), (3.0, 0.5), 2.0),
                                     rel=1e-6)


def test_radius_scaling():
    """Scaling the points and the radius together scales the DIP."""
    p1, p2 = (0.3, -0.2), (1.1, 0.7)
    base = dip_length(p1, (0.5, 0.3), p2, (2.0, 0.4), 1.0)[0]
    scaled = dip_length(np.multiply(p1, 7), (0.5, 0.3), np.multiply(p2, 7), (2.0, 0.4), 7.0)[0]
    assert scaled == pytest.approx(7 * base, rel=1e-12)


@pytest.mark.parametrize('kwargs', [
    {'interval1': (0.0, -0.1)}, {'interval2': (0.0, 7.0)}, {'p1': (math.nan, 0.0)},
    {'turning_radius': 0.0}, {'interval1': (math.inf, 1.0)},
])
def test_bad_input_raises(kwargs):
    """Invalid intervals, points and radii raise ValueError."""
    args = {'p1': (0.0, 0.0), 'interval1': (0.0, 1.0), 'p2': (1.0, 1.0),
            'interval2': (0.0, 1.0), 'turning_radius': 1.0}
    args.update(kwargs)
    with pytest.raises(ValueError):
        dip_length(**args)
