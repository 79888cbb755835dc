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


"""What test modules share: rclpy and Ray (mandatory where CI says so), a domain, children."""

import importlib
import os
from pathlib import Path
import re

import pytest


def import_rclpy():
    """
    Return the rclpy module.

    Without it the calling test module is skipped, unless ``WISM_REQUIRE_ROS`` is set
    to anything but 0 (CI sets it): then the import error fails the run.
    """
    if os.environ.get('WISM_REQUIRE_ROS', '0') not in ('', '0'):
        return importlib.import_module('rclpy')
    return pytest.importorskip('rclpy', reason='rclpy is not installed: pip install -e .[ros]')


def import_ray():
    """
    Return the ray module, as :func:`import_rclpy` does rclpy.

    ``WISM_REQUIRE_RAY`` (set by CI) turns the skip without it into a failure.
    """
    if os.environ.get('WISM_REQUIRE_RAY', '0') not in ('', '0'):
        return importlib.import_module('ray')
    return pytest.importorskip('ray', reason="Ray is not installed: pip install -e '.[ray]'")


def euclidean_length(points, sequence, closed=True) -> float:
    """Return the length of the polygon through ``points`` in ``sequence`` order (numpy)."""
    import numpy as np

    ordered = np.asarray(points, dtype=float)[np.asarray(sequence)]
    legs = np.diff(np.concatenate([ordered, ordered[:1]]) if closed else ordered, axis=0)
    return float(np.hypot(legs[:, 0], legs[:, 1]).sum())


def leg_lengths(points, sequence, headings, turning_radius=1.0, closed=True) -> list:
    """
    Return the Dubins length of every leg, by the scalar dubins_length (checked by OMPL).

    ``headings[i]`` is the heading at ``points[sequence[i]]``; the one tour-length oracle
    of the tests (their sum is the tour's length).
    """
    import numpy as np

    from wism_planner.dubins import dubins_length

    ordered = np.asarray(points, dtype=float)[sequence]
    n = len(ordered)
    return [dubins_length((*ordered[i], headings[i]),
                          (*ordered[(i + 1) % n], headings[(i + 1) % n]), turning_radius)
            for i in (range(n) if closed else range(n - 1))]


def dense_optimum(points, sequence, turning_radius, k, closed=True, intervals=None):
    """
    Return the best tour over k uniform headings per location (numpy DP, not IRIS).

    A feasible tour's length, so at least the DTP's optimum, and it converges to that
    optimum as k grows; ``closed=False`` omits the closing leg (free end headings).
    ``intervals`` (n, 2) rows (low, width) per point (``points`` order) restrict each
    location's headings to k samples of its interval, its bounds included (width 0: the
    one heading).
    """
    import numpy as np

    from wism_planner.dubins import dubins_lengths

    ordered = np.asarray(points, dtype=float)[sequence]
    n = len(ordered)
    full = np.arange(k) * (2 * np.pi / k)
    if intervals is None:
        samples = [full] * n
    else:
        bounds = np.asarray(intervals, dtype=float)[sequence]
        samples = [full if width >= 2 * np.pi else low + width * np.linspace(0.0, 1.0, k)
                   for low, width in bounds]
    weights = []
    for i in range(n if closed else n - 1):
        a, b = ordered[i], ordered[(i + 1) % n]
        h1, h2 = (g.ravel() for g in np.meshgrid(samples[i], samples[(i + 1) % n],
                                                 indexing='ij'))
        starts = np.column_stack([np.full(k * k, a[0]), np.full(k * k, a[1]), h1])
        ends = np.column_stack([np.full(k * k, b[0]), np.full(k * k, b[1]), h2])
        weights.append(dubins_lengths(starts, ends, turning_radius).reshape(k, k))
    if not weights:
        return 0.0
    # cost[s, j]: best walk from heading s at location 0 to heading j at the current one.
    cost = weights[0].copy()
    for w in weights[1:-1] if closed else weights[1:]:
        cost = np.min(cost[:, :, None] + w[None, :, :], axis=1)
    if not closed:
        return float(cost.min())
    return float(np.min(cost[:, :, None] + weights[-1][None, :, :], axis=1).diagonal().min())


def chain_of(points, intervals, sequence, start, end):
    """Return the path's locations and intervals for ``sequence`` (the oracle's own)."""
    import numpy as np

    free = np.array([[0.0, 2.0 * np.pi]])
    locations = [np.asarray(points, dtype=float)[list(sequence)]]
    bounds = [free.repeat(len(sequence), 0) if intervals is None else
              np.asarray(intervals, dtype=float)[list(sequence)]]
    if start is not None:
        locations.insert(0, np.array([start[:2]]))
        bounds.insert(0, np.array([[start[2], 0.0]]))
    if not isinstance(end, str):
        locations.append(np.array([end[:2]]))
        bounds.append(np.array([[end[2], 0.0]]))
    return np.vstack(locations), np.vstack(bounds)


def brute_force(points, start, end, intervals, k=72):
    """Return the best path over every order and k headings per target (feasible)."""
    import itertools
    import math

    import numpy as np

    best = math.inf
    for order in itertools.permutations(range(len(points))):
        if end == 'closed' and start is None and order[0] != 0:
            continue
        locations, bounds = chain_of(points, intervals, order, start, end)
        best = min(best, dense_optimum(locations, np.arange(len(locations)), 1.0, k,
                                       closed=end == 'closed', intervals=bounds))
    return best


def planned_warnings(message: str) -> int:
    """
    Return N of a plan's status message, `planned` (N = 0) or `planned (N warnings)`.

    The interface's contract: a phase the budget cut adds a warning; a loaded machine may cut
    one (LKH's child on a busy CI runner), so a test of something else accepts either form.
    """
    match = re.fullmatch(r'planned(?: \(([1-9][0-9]*) warnings\))?', message)
    assert match, f'not a plan status: {message!r}'
    return int(match.group(1) or 0)


def private_domain_id() -> int:
    """
    Return a ROS domain id of this process's own, away from the default 0.

    Under pytest-xdist each worker gets its own (101..); a plain run takes one from its pid
    (1..100).
    """
    worker = os.environ.get('PYTEST_XDIST_WORKER', '')
    if worker.startswith('gw'):
        return 101 + int(worker[2:]) % 100
    return 1 + os.getpid() % 100


def child_processes() -> list:
    """
    Return the pids of this process's children (Linux /proc).

    Leaves out multiprocessing's resource tracker: the first spawned pool of a process
    (a labelling or benchmark test) starts it, and it lives as long as the process.
    """
    me = os.getpid()
    children = []
    for entry in os.listdir('/proc'):
        if entry.isdigit():
            try:
                stat = (Path('/proc') / entry / 'stat').read_text()
                command = (Path('/proc') / entry / 'cmdline').read_bytes()
            except OSError:
                continue
            # The command name (in parentheses) may hold spaces; the parent pid follows it.
            if int(stat.rsplit(')', 1)[1].split()[1]) == me and \
                    b'multiprocessing.resource_tracker' not in command:
                children.append(int(entry))
    return children
