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

"""Faults never cost a plan: an LKH child that dies or lies, a missing elkai."""

import math
import time
import warnings

import numpy as np
import pytest

from support import child_processes, euclidean_length
from wism_planner import etsp, plan_tour
from wism_planner.service import PlanningService

# A fake elkai for the LKH child (found first on its PYTHONPATH): each solve_problem fails
# another way.
FAKE_SOLVERS = {
    'raises': 'def solve_problem(params, problem):\n    raise RuntimeError("boom")\n',
    'nonsense': 'def solve_problem(params, problem):\n    return [1, 1, 2]\n',
    'killed': ('import os\nimport signal\n\n\ndef solve_problem(params, problem):\n'
               '    os.kill(os.getpid(), signal.SIGKILL)\n'),
}
POINTS = np.random.default_rng(3).uniform(-6.0, 6.0, (40, 2))


@pytest.fixture(params=list(FAKE_SOLVERS))
def broken_lkh(request, tmp_path, monkeypatch):
    package = tmp_path / 'elkai'
    package.mkdir()
    (package / '__init__.py').write_text('')
    (package / '_elkai.py').write_text(FAKE_SOLVERS[request.param])
    monkeypatch.setenv('PYTHONPATH', str(tmp_path))
    return request.param


def assert_valid(tour):
    assert sorted(tour.sequence.tolist()) == list(range(len(POINTS)))
    assert math.isfinite(tour.cost) and tour.cost >= euclidean_length(POINTS, tour.sequence)


@pytest.mark.parametrize('method', ['baseline', 'mwism-ea', 'aa', 'sa'])
def test_a_failing_lkh_child_costs_its_tour_not_the_plan(broken_lkh, method):
    options = {'max_generations': 5} if method == 'mwism-ea' else {}
    tour = plan_tour(POINTS, time_limit=2.0, method=method, seed=1, **options)
    assert_valid(tour)
    assert any('LKH failed' in warning for warning in tour.warnings), tour.warnings
    assert child_processes() == []


def test_a_failing_lkh_leaves_the_fixed_heading_order_to_the_incumbent(broken_lkh):
    intervals = np.column_stack([np.linspace(0.0, 6.0, len(POINTS)), np.zeros(len(POINTS))])
    tour = plan_tour(POINTS, time_limit=2.0, seed=1, heading_intervals=intervals)
    assert_valid(tour)
    assert any('LKH failed' in warning for warning in tour.warnings), tour.warnings


def test_a_failing_lkh_leaves_the_heading_aware_order_to_the_incumbent(broken_lkh):
    # Narrow intervals: awism-ea alternates LKH orders on the path's ATSP with IRIS.
    lows = np.linspace(0.0, 6.0, len(POINTS))
    intervals = np.column_stack([lows, np.full(len(POINTS), 0.4)])
    tour = plan_tour(POINTS, time_limit=2.0, seed=1, start=(0.0, 0.0, 1.0), end='open',
                     heading_intervals=intervals)
    assert_valid(tour)
    offsets = np.mod(tour.headings - lows[tour.sequence], 2.0 * math.pi)
    assert np.all(offsets <= 0.4 + 1e-9)
    assert any('LKH failed' in warning for warning in tour.warnings), tour.warnings
    assert child_processes() == []


def test_a_missing_elkai_is_said_once_per_process_not_per_plan(monkeypatch):
    monkeypatch.setattr(etsp, 'lkh_available', lambda: False)
    etsp.warn_lkh_missing.cache_clear()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter('always')
        tours = [plan_tour(POINTS, time_limit=0.5, method=method, seed=1)
                 for method in ('awism-ea', 'mwism-ea', 'baseline')]
    said = [w for w in caught if 'elkai' in str(w.message)]
    assert len(said) == 1 and said[0].category is RuntimeWarning
    for tour in tours:
        assert_valid(tour)
        assert not any('elkai' in warning for warning in tour.warnings), tour.warnings
    logs = []
    service = PlanningService({'time_limit': 0.3},
                              on_log=lambda level, message: logs.append((level, message)),
                              warm_up=False)
    service.start()
    try:
        assert service.submit(POINTS) == 'queued'
        end = time.perf_counter() + 30.0
        while (service.busy or not service.completed) and time.perf_counter() < end:
            time.sleep(0.01)
    finally:
        service.shutdown()
    assert service.completed == 1
    assert [message for level, message in logs if 'elkai' in message and level == 'warning'] \
        == [etsp.LKH_MISSING + '; in a colcon workspace: pip install elkai']
    etsp.warn_lkh_missing.cache_clear()
