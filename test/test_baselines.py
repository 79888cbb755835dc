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


"""The paper's baselines: AA, SA_k, the bisector headings and the tour length."""

import math

import numpy as np
import pytest
from support import leg_lengths

from wism_planner.baselines import (alternating_headings, bisector_headings, sampled_tour,
                                    tour_length)
from wism_planner.dtp import solve_dtp
from wism_planner.etsp import etsp_sequence
from wism_planner.instances import random_instance


def test_baselines_order_as_in_the_paper():
    """AA (straight legs) costs more than IRIS headings on one sequence; SA_8 beats AA."""
    points = random_instance(15, 1.0, seed=10)
    sequence = etsp_sequence(points)
    aa = tour_length(points, sequence, alternating_headings(points, sequence), 1.0)
    baseline = solve_dtp(points, sequence).cost
    assert baseline <= aa
    seq, headings, length = sampled_tour(points, 8)
    assert sorted(seq) == list(range(15))
    assert length == pytest.approx(sum(leg_lengths(points, seq, headings)), rel=1e-9)
    assert length < aa


def test_tour_length_is_the_sum_of_the_scalar_legs(hard_instance):
    """The batch tour length equals the legs by the scalar formula (OMPL-checked)."""
    sequence = np.arange(len(hard_instance))
    headings = np.random.default_rng(0).uniform(0.0, 2.0 * math.pi, len(sequence))
    for radius in (0.5, 3.0):
        assert tour_length(hard_instance, sequence, headings, radius) == pytest.approx(
            sum(leg_lengths(hard_instance, sequence, headings, radius)), rel=1e-9, abs=1e-12)


@pytest.mark.parametrize('n', [3, 4, 7])
def test_bisector_headings_are_tangents_of_a_regular_polygon(n):
    """On a regular polygon driven counter-clockwise, the chord direction is the tangent."""
    angles = 2.0 * math.pi * np.arange(n) / n
    points = np.column_stack([np.cos(angles), np.sin(angles)]) * 4.0
    headings = bisector_headings(points, np.arange(n))
    tangents = np.mod(angles + math.pi / 2, 2.0 * math.pi)
    np.testing.assert_allclose(np.cos(headings - tangents), 1.0, atol=1e-12)


def test_alternating_headings_drive_every_other_leg_straight():
    """AA: legs 0-1, 2-3, ... are straight lines (their Dubins length is the chord)."""
    points = random_instance(9, 0.2, seed=4)
    sequence = etsp_sequence(points)
    headings = alternating_headings(points, sequence)
    legs = leg_lengths(points, sequence, headings)
    ordered = points[sequence]
    for i in range(0, 8, 2):
        assert legs[i] == pytest.approx(math.dist(ordered[i], ordered[i + 1]), rel=1e-9)


def test_sampling_with_more_headings_never_costs_more_on_nested_samples():
    """SA_8's headings include SA_4's, so its optimum (the GTSP's) cannot be longer."""
    points = random_instance(8, 0.5, seed=9)
    _, _, four = sampled_tour(points, 4)
    _, _, eight = sampled_tour(points, 8)
    assert eight <= four * (1 + 1e-6)
