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


"""Euclidean TSP tours: LKH's (in a child process) and our own construction."""

import itertools
import threading
import time

import numpy as np
import pytest
from support import euclidean_length

from wism_planner import etsp
from wism_planner.etsp import etsp_sequence, euclidean_tour
from wism_planner.instances import random_instance


def test_etsp_sequence_is_optimal_on_small_instances():
    """The LKH tour is a permutation starting at 0 and optimal for 8 points (brute force)."""
    points = random_instance(8, 1.0, seed=5)
    sequence = etsp_sequence(points)
    assert sequence[0] == 0 and sorted(sequence) == list(range(8))

    best = min(euclidean_length(points, (0, *p)) for p in itertools.permutations(range(1, 8)))
    assert euclidean_length(points, sequence) == pytest.approx(best, rel=1e-9)


def test_the_lkh_child_finds_elkai_through_the_site_module_where_its_folder_fails(
        tmp_path, monkeypatch):
    """The child starts without the site module; a folder without elkai costs no tour."""
    command = etsp._child_command()
    assert command[-1] != str(tmp_path)
    monkeypatch.setattr(etsp, '_child_command', lambda: [*command[:-1], str(tmp_path)])
    points = random_instance(7, 1.0, seed=4)
    sequence = etsp_sequence(points)
    best = min(euclidean_length(points, (0, *p)) for p in itertools.permutations(range(1, 7)))
    assert euclidean_length(points, sequence) == pytest.approx(best, rel=1e-9)


def best_two_opt_gain(points, sequence) -> float:
    """Return the largest length saved by one 2-opt move (brute force over all leg pairs)."""
    order = points[np.asarray(sequence)]
    n = len(order)
    nxt = np.roll(order, -1, axis=0)
    leg = np.hypot(*(nxt - order).T)
    # Replacing legs (a, a+1) and (b, b+1) by (a, b) and (a+1, b+1):
    ab = np.hypot(*(order[:, None, :] - order[None, :, :]).transpose(2, 0, 1))
    nn = np.hypot(*(nxt[:, None, :] - nxt[None, :, :]).transpose(2, 0, 1))
    gain = leg[:, None] + leg[None, :] - ab - nn
    near = np.abs(np.subtract.outer(np.arange(n), np.arange(n))) % (n - 1) <= 1
    gain[near] = 0.0  # the same or adjacent legs: not a move
    return float(gain.max())


@pytest.mark.parametrize('density', [10.0, 0.1])
def test_etsp_sequence_has_no_improving_two_opt_move(density):
    """Dense instances (legs far below 1 m) get as good tours as sparse ones."""
    points = random_instance(80, density, seed=6)
    sequence = etsp_sequence(points)
    assert best_two_opt_gain(points, sequence) <= 1e-6 * euclidean_length(points, sequence)


def test_lkh_leaves_other_threads_running():
    """LKH runs outside the interpreter: a ROS executor thread is not frozen meanwhile."""
    points = random_instance(400, 1.0, seed=7)
    done = threading.Event()
    worker = threading.Thread(target=lambda: (etsp_sequence(points), done.set()))
    worker.start()
    gaps = []
    last = time.perf_counter()
    while not done.is_set():
        time.sleep(0.005)
        now = time.perf_counter()
        gaps.append(now - last)
        last = now
    worker.join()
    # In-process, elkai held the GIL for the whole solve (about 1.5 s here).
    assert max(gaps) < 0.5


@pytest.mark.parametrize('density', [0.1, 1.0, 100.0])
def test_our_euclidean_tour_is_close_to_lkh(density):
    """Our Hilbert order + 2-opt + Or-opt: a permutation from 0, within 10 % of LKH."""
    points = random_instance(300, density, seed=8)
    ours = euclidean_tour(points)
    assert ours[0] == 0 and sorted(ours) == list(range(300))
    assert euclidean_length(points, ours) <= 1.10 * euclidean_length(points,
                                                                     etsp_sequence(points))


@pytest.mark.parametrize('seed', range(4))
def test_our_euclidean_tour_is_two_opt_optimal_where_neighbours_are_everyone(seed):
    """With 11 targets every target is among each one's 10 candidates: a full 2-opt optimum."""
    points = random_instance(11, 1.0, seed=seed)
    ours = euclidean_tour(points)
    assert best_two_opt_gain(points, ours) <= 1e-9 * euclidean_length(points, ours)


def test_our_euclidean_tour_takes_the_hard_instances(hard_instance):
    ours = euclidean_tour(hard_instance)
    assert sorted(ours) == list(range(len(hard_instance)))
