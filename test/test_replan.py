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

"""Replanning from an earlier tour: matching, seeding, never longer than the seed."""

import json
import math
import time

import numpy as np
import pytest

from wism_planner import plan_tour
from wism_planner.cli import plan_main
from wism_planner.dubins import dubins_length
from wism_planner.replan import match_targets, MATCH_TOLERANCE

TWO_PI = 2.0 * math.pi

# Under pytest-xdist (--dist loadgroup) one worker runs the module: `earlier` plans once.
pytestmark = pytest.mark.xdist_group('replan')


@pytest.fixture(scope='module')
def earlier():
    points = np.random.default_rng(1).uniform(-6.0, 6.0, (40, 2))
    return plan_tour(points, time_limit=1.0, seed=1)


def path_length(poses, closed):
    """Return the Dubins length through ``poses`` (x, y, heading), by the scalar kernel."""
    pairs = zip(poses, poses[1:] + poses[:1]) if closed else zip(poses, poses[1:])
    return sum(dubins_length(a, b) for a, b in pairs)


def test_targets_match_by_position_one_to_one():
    rng = np.random.default_rng(2)
    old = rng.uniform(-5.0, 5.0, (30, 2))
    old[5] = old[4]                                    # a duplicate
    new = np.vstack([old[3:], rng.uniform(-5.0, 5.0, (4, 2))])   # three left, four new
    new[0] += 0.5 * MATCH_TOLERANCE                    # moved within the tolerance
    new[1] += 10.0 * MATCH_TOLERANCE                   # moved beyond it
    matches = match_targets(old, new)
    for k, point in enumerate(old):
        near = np.flatnonzero(np.all(np.abs(new - point) <= MATCH_TOLERANCE, axis=1))
        if matches[k] >= 0:
            assert matches[k] in near
        else:
            # Unmatched only when every new target there is taken by another old one.
            assert all(index in matches[:k] for index in near)
    assert len(set(matches[matches >= 0].tolist())) == int(np.sum(matches >= 0))
    # The three that left; the one moved within the tolerance; the duplicated point twice,
    # its twin in the new set only once (the copy moved beyond the tolerance is another).
    assert matches[:3].tolist() == [-1, -1, -1] and matches[3] == 0
    assert matches[4:7].tolist() == [2, -1, 3]


def test_an_added_target_is_never_longer_than_any_insertion_into_the_old_order(earlier):
    new_point = np.array([[0.7, -2.1]])
    points = np.vstack([earlier.points, new_point])
    tour = plan_tour(points, time_limit=0.5, seed=2, initial=earlier)
    assert sorted(tour.sequence.tolist()) == list(range(41))
    old = [(*earlier.points[t], h) for t, h in zip(earlier.sequence, earlier.headings)]
    best = math.inf
    for position in range(len(old)):
        for heading in TWO_PI * np.arange(8) / 8:
            poses = old[:position] + [(*new_point[0], heading)] + old[position:]
            best = min(best, path_length(poses, closed=True))
    assert tour.cost <= best + 1e-9


def test_a_removed_target_is_never_longer_than_the_old_order_without_it(earlier):
    gone = int(earlier.sequence[7])
    keep = [t for t in range(40) if t != gone]
    tour = plan_tour(earlier.points[keep], time_limit=0.5, seed=2, initial=earlier)
    old = [(*earlier.points[t], h) for t, h in zip(earlier.sequence, earlier.headings)
           if t != gone]
    assert tour.cost <= path_length(old, closed=True) + 1e-9


def test_the_visited_part_leaves_a_path_from_the_vehicle(earlier):
    """Ten targets visited: the rest, from the tenth's pose, open; never longer than before."""
    order = earlier.sequence
    start = (*earlier.points[order[9]], earlier.headings[9])
    rest = earlier.points[order[10:]]
    started = time.perf_counter()
    tour = plan_tour(rest, time_limit=0.3, seed=2, start=start, end='open', initial=earlier)
    assert time.perf_counter() - started < 0.3 + 0.5
    first = tour.sample(0.1)[0]
    assert first[:2] == pytest.approx(np.array(start[:2]))
    assert abs(math.remainder(first[2] - start[2], TWO_PI)) < 1e-9
    old = [start] + [(*earlier.points[t], h) for t, h in zip(order[10:], earlier.headings[10:])]
    assert tour.cost <= path_length(old, closed=False) + 1e-9


def test_an_unrelated_tour_falls_back_to_a_fresh_plan(earlier):
    points = np.random.default_rng(9).uniform(50.0, 60.0, (20, 2))
    tour = plan_tour(points, time_limit=0.3, seed=1, initial=earlier)
    assert sorted(tour.sequence.tolist()) == list(range(20))
    assert any('shares 0 of 20 targets: planned from scratch' in warning
               for warning in tour.warnings)


@pytest.mark.parametrize('initial', [[0, 1, 2], [0, 0, 1, 2, 3, 4], [0.5, 1, 2, 3, 4, 5],
                                     'tour', {'sequence': [0, 1]}])
def test_an_initial_that_is_no_order_is_refused_naming_it(initial):
    points = np.random.default_rng(3).uniform(-3.0, 3.0, (6, 2))
    with pytest.raises(ValueError, match='initial'):
        plan_tour(points, time_limit=0.5, initial=initial)


def test_a_permutation_seeds_the_plan_and_cancel_holds(earlier):
    order = np.random.default_rng(4).permutation(40)
    started = time.perf_counter()
    tour = plan_tour(earlier.points, time_limit=30.0, seed=1, initial=order,
                     should_stop=lambda: time.perf_counter() - started > 0.2)
    assert time.perf_counter() - started < 0.2 + 0.1 + 0.3
    assert tour.stop_reason == 'cancelled'
    assert sorted(tour.sequence.tolist()) == list(range(40))


def test_the_cli_replans_from_its_own_json(tmp_path, earlier, capsys):
    previous = tmp_path / 'previous.json'
    previous.write_text(json.dumps(earlier.to_dict()))
    targets = tmp_path / 'targets.txt'
    targets.write_text('\n'.join(f'{x} {y}' for x, y in earlier.points[5:]) + '\n')
    out = tmp_path / 'tour.json'
    assert plan_main(['--targets', str(targets), '--initial', str(previous), '--time-limit',
                      '0.3', '--seed', '1', '--json', str(out), '--quiet']) == 0
    assert sorted(json.loads(out.read_text())['sequence']) == list(range(35))
    for text in ('not json', json.dumps({'sequence': [0, 1]})):
        previous.write_text(text)
        assert plan_main(['--targets', str(targets), '--initial', str(previous),
                          '--time-limit', '0.3', '--quiet']) == 2
        assert '--initial' in capsys.readouterr().err
