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


import json
import math
import os
from pathlib import Path
import re
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

from support import planned_warnings
from wism_planner import service as service_module
from wism_planner.instances import random_instance
from wism_planner.service import (check_parameters, coerce_parameter, PARAMETERS,
                                  PlanningService)
import yaml


class Recorder:
    """Collects what the service reports, with the time of each report."""

    def __init__(self):
        self.results = []
        self.progress = []
        self.logs = []
        self.statuses = []
        self.done = threading.Event()

    def on_result(self, request, tour, poses):
        self.results.append((time.perf_counter(), request, tour, poses))
        self.done.set()

    def on_progress(self, request, event):
        self.progress.append((time.perf_counter(), event))

    def on_log(self, level, message):
        self.logs.append((level, message))

    def on_status(self, status):
        self.statuses.append(status)


@pytest.fixture
def service():
    made = []

    def make(parameters=None, warm_up=False):
        recorder = Recorder()
        svc = PlanningService(parameters, on_result=recorder.on_result,
                              on_progress=recorder.on_progress, on_log=recorder.on_log,
                              on_status=recorder.on_status, warm_up=warm_up)
        svc.start()
        made.append(svc)
        return svc, recorder

    yield make
    for svc in made:
        svc.shutdown()


def wait_idle(svc, timeout=30.0):
    deadline = time.perf_counter() + timeout
    while svc.busy and time.perf_counter() < deadline:
        time.sleep(0.005)
    assert not svc.busy


def outcome(status):
    """Return a status message without its warning count: a loaded machine may add one."""
    return status.message.split(' (')[0]


def test_parameters_are_coerced_and_validated():
    """Integers pass as doubles; wrong types, ranges, choices and pairs are rejected."""
    assert coerce_parameter('time_limit', 5) == 5.0
    assert isinstance(coerce_parameter('time_limit', 5), float)
    for name, value in [('time_limit', 'fast'), ('time_limit', -1.0), ('time_limit', True),
                        ('population_size', 10.5), ('method', 'genetic'),
                        ('mutation_probability', 1.5), ('seed', -2), ('nonsense', 1)]:
        with pytest.raises(ValueError):
            coerce_parameter(name, value)
    with pytest.raises(ValueError, match='elite_size'):
        check_parameters({'population_size': 10, 'elite_size': 10})
    defaults = check_parameters({})
    assert defaults == {name: spec.default for name, spec in PARAMETERS.items()}


def test_read_only_and_invalid_changes_leave_the_parameters_unchanged(service):
    """A rejected change reports its reason and changes nothing."""
    svc, _ = service()
    before = svc.parameters
    with pytest.raises(ValueError, match='read-only'):
        svc.set_parameters({'model_path': '/tmp/other.npz'})
    with pytest.raises(ValueError, match='tournament_size'):
        svc.set_parameters({'tournament_size': 500})
    assert svc.parameters == before
    assert svc.set_parameters({'time_limit': 2})['time_limit'] == 2.0


def test_a_target_set_is_planned_and_reported(service):
    """One result with progress before it; costs are finite and the log has two lines."""
    svc, recorder = service({'time_limit': 0.5, 'seed': 1})
    points = random_instance(30, 1.0, seed=1)
    assert svc.submit(points, 'odom') == 'queued'
    assert recorder.done.wait(30.0)
    wait_idle(svc)
    (_, request, tour, _), = recorder.results
    assert request.frame_id == 'odom' and sorted(tour.sequence) == list(range(30))
    costs = [event.best_cost for _, event in recorder.progress]
    assert costs and all(np.isfinite(c) for c in costs)
    assert all(b <= a for a, b in zip(costs, costs[1:])) and costs[-1] >= tour.cost
    infos = [m for level, m in recorder.logs if level == 'info']
    assert any(m.startswith('planning 30 targets') for m in infos)
    assert any(m.startswith('planned 30 targets: cost') for m in infos)


def test_an_empty_frame_falls_back_to_the_frame_parameter(service):
    """Messages with an empty frame_id get the frame_id parameter."""
    svc, recorder = service({'time_limit': 0.2, 'frame_id': 'world'})
    svc.submit(random_instance(5, 1.0, seed=2), '')
    assert recorder.done.wait(30.0)
    assert recorder.results[0][1].frame_id == 'world'


def test_identical_sets_do_not_restart_the_planner(service):
    """Repeats of the set being planned or last planned are ignored; changes are not."""
    svc, recorder = service({'time_limit': 0.3, 'seed': 1})
    points = random_instance(20, 1.0, seed=3)
    assert svc.submit(points, 'map') == 'queued'
    assert svc.submit(points.copy(), 'map') == 'duplicate'
    wait_idle(svc)
    assert svc.submit(points, 'map') == 'duplicate'
    assert svc.submit(points, 'odom') == 'queued'
    wait_idle(svc)
    svc.set_parameters({'time_limit': 0.25})
    assert svc.submit(points, 'odom') == 'queued'
    wait_idle(svc)
    assert len(recorder.results) == 3


def test_a_new_set_preempts_the_running_plan(service):
    """The running plan stops promptly and only the newest set is answered."""
    svc, recorder = service({'time_limit': 20.0, 'seed': 1})
    first = random_instance(100, 1.0, seed=4)
    second = random_instance(40, 1.0, seed=5)
    svc.submit(first, 'map')
    time.sleep(0.5)
    assert svc.busy
    svc.set_parameters({'time_limit': 0.5})
    t0 = time.perf_counter()
    svc.submit(second, 'map')
    assert recorder.done.wait(30.0)
    (t_result, request, tour, _), = recorder.results
    assert len(tour.sequence) == 40
    # The second plan had its whole 0.5 s: the first one let go quickly.
    assert t_result - t0 < 0.5 + 1.0
    assert svc.cancelled == 1
    assert any('cancelled' in m for _, m in recorder.logs)
    preempted, planned = recorder.statuses
    assert (preempted.level, preempted.message) == (
        'warn', 'cancelled: preempted by a newer target set')
    assert preempted.values['targets'] == '100'
    assert planned.level == ('warn' if planned_warnings(planned.message) else 'ok')
    assert float(planned.values['cost']) == tour.cost
    assert planned.values['targets'] == '40' and planned.values['stop_reason'] == \
        tour.stop_reason


def test_many_rapid_requests_only_the_last_is_answered(service):
    """A burst of different sets yields one result, for the last set."""
    svc, recorder = service({'time_limit': 0.4, 'seed': 1})
    sets = [random_instance(10 + k, 1.0, seed=k) for k in range(12)]
    for points in sets:
        svc.submit(points, 'map')
    wait_idle(svc)
    assert len(recorder.results[-1][2].sequence) == len(sets[-1])
    assert len(recorder.results) <= 2  # the first may finish before the burst arrives


def test_cancel_stops_without_publishing(service):
    """~/cancel ends the run within a fraction of a second; nothing is delivered."""
    svc, recorder = service({'time_limit': 30.0})
    svc.submit(random_instance(100, 1.0, seed=6), 'map')
    time.sleep(0.4)
    t0 = time.perf_counter()
    assert svc.cancel()
    wait_idle(svc)
    assert time.perf_counter() - t0 < 1.0
    assert recorder.results == []
    assert not svc.cancel()
    (status,) = recorder.statuses
    assert (status.level, status.message) == ('warn', 'cancelled')


def test_bad_input_is_rejected_once_and_the_service_keeps_working(service):
    """Empty and non-finite sets are logged as errors; the next good set is planned."""
    svc, recorder = service({'time_limit': 0.3})
    assert svc.submit(np.zeros((0, 2)), 'map').startswith('rejected')
    bad = random_instance(6, 1.0, seed=7)
    bad[2, 0] = np.nan
    assert 'point 2' in svc.submit(bad, 'map')
    errors = [m for level, m in recorder.logs if level == 'error']
    assert len(errors) == 2
    assert [s.level for s in recorder.statuses] == ['error', 'error']
    assert recorder.statuses[1].message.startswith('rejected: ') and \
        'point 2' in recorder.statuses[1].message
    svc.submit(random_instance(6, 1.0, seed=7), 'map')
    assert recorder.done.wait(30.0)
    wait_idle(svc)
    planned = recorder.statuses[-1]
    assert planned.level == ('warn' if planned_warnings(planned.message) else 'ok')


def test_duplicates_are_merged_with_a_warning_and_small_sets_are_exact(service):
    """Duplicate targets warn; one to three targets are planned without the EA."""
    svc, recorder = service({'time_limit': 0.5})
    svc.submit(np.array([[0.0, 0.0], [3.0, 1.0], [0.0, 0.0]]), 'map')
    assert recorder.done.wait(30.0)
    tour = recorder.results[0][2]
    assert tour.generations == 0 and sorted(tour.sequence) == [0, 1, 2]
    assert any(level == 'warning' and 'duplicates' in m for level, m in recorder.logs)


def test_tight_budgets_warn_and_still_plan(service):
    """Too many targets for the budget: a warning, then a tour."""
    svc, recorder = service({'time_limit': 0.5})
    svc.submit(random_instance(200, 1.0, seed=8), 'map')
    assert recorder.done.wait(30.0)
    assert any(level == 'warning' and 'tight budget' in m for level, m in recorder.logs)


def test_cost_stream_is_rate_limited(service):
    """At most cost_rate progress reports per second."""
    svc, recorder = service({'time_limit': 1.5, 'cost_rate': 4.0, 'seed': 2})
    svc.submit(random_instance(100, 1.0, seed=9), 'map')
    assert recorder.done.wait(30.0)
    times = [t for t, _ in recorder.progress]
    assert 1 <= len(times) <= 1.5 * 4 + 1
    assert all(b - a >= 0.25 - 1e-3 for a, b in zip(times, times[1:]))


def test_requests_during_warm_up_are_queued_and_shutdown_joins(service):
    """A set sent before the kernels are ready is planned after; no thread survives."""
    before = threading.active_count()
    svc, recorder = service({'time_limit': 0.3}, warm_up=True)
    svc.submit(random_instance(8, 1.0, seed=10), 'map')
    assert recorder.done.wait(60.0)
    assert svc.ready
    assert any(m.startswith('ready') for _, m in recorder.logs)
    # Its budget counts from when planning could start: the whole time_limit, not what
    # was left after the warm-up.
    (planning,) = [m for _, m in recorder.logs if m.startswith('planning 8 targets')]
    given = float(re.search(r'budget ([0-9.]+) s', planning).group(1))
    assert 0.9 * 0.3 <= given <= 0.3
    svc.shutdown()
    assert threading.active_count() == before
    assert svc.submit(random_instance(8, 1.0, seed=11), 'map').startswith('rejected')


def test_raising_callbacks_cost_only_their_message(service):
    """A logger, subscriber or publisher that raises never stops the worker."""
    delivered = []

    def broken_log(level, message):
        raise RuntimeError('logger down')

    def broken_progress(request, event):
        raise RuntimeError('subscriber down')

    def flaky_result(request, tour, poses):
        delivered.append(len(tour.sequence))
        if len(delivered) == 1:
            raise RuntimeError('publisher down')

    svc = PlanningService({'time_limit': 0.2}, on_result=flaky_result,
                          on_progress=broken_progress, on_log=broken_log, warm_up=False)
    svc.start()
    try:
        for n in (6, 7):
            svc.submit(random_instance(n, 1.0, seed=n), 'map')
            deadline = time.perf_counter() + 30.0
            while len(delivered) < n - 5 and time.perf_counter() < deadline:
                time.sleep(0.005)
        assert delivered == [6, 7]
    finally:
        svc.shutdown()


def test_a_successful_cancel_means_nothing_is_delivered(service):
    """Cancels at random moments: when cancel() says True, that set's result never comes."""
    svc, recorder = service({'time_limit': 0.05, 'seed': 1})
    rng = np.random.default_rng(0)
    for k in range(30):
        points = random_instance(20, 1.0, seed=100 + k)
        svc.submit(points, 'map')
        time.sleep(float(rng.uniform(0.0, 0.08)))
        cancelled = svc.cancel()
        wait_idle(svc)
        answered = any(len(tour.points) == 20 and np.array_equal(tour.points, points)
                       for _, _, tour, _ in recorder.results)
        assert not (cancelled and answered), k


def test_config_file_holds_every_default_with_its_type():
    """config/wism_planner.yaml lists all parameters, doubles as float literals."""
    config = Path(__file__).resolve().parent.parent / 'config' / 'wism_planner.yaml'
    (node,) = yaml.safe_load(config.read_text()).values()
    values = node['ros__parameters']
    assert set(values) == set(PARAMETERS)
    for name, spec in PARAMETERS.items():
        assert values[name] == spec.default and type(values[name]) is spec.kind, name


def test_a_waiting_set_is_replaced_by_a_newer_one_and_planned_on_the_pose(service):
    """use_start: sets wait for a pose; the newest waits, cancel drops it, a pose plans it."""
    svc, recorder = service({'time_limit': 0.3, 'seed': 1, 'use_start': True})
    first = np.random.default_rng(1).uniform(-3.0, 3.0, (6, 2))
    second = np.random.default_rng(2).uniform(-3.0, 3.0, (7, 2))
    assert svc.submit(first, 'map') == 'waiting'
    assert svc.submit(second, 'map') == 'waiting'
    assert svc.submit(second, 'map') == 'duplicate'
    assert svc.busy is False and svc.cancel() is True
    assert svc.set_pose('start', (1.0, 2.0, 0.3), 'map') == 'kept'
    time.sleep(0.2)
    assert recorder.results == []
    assert svc.submit(second, 'map') == 'queued'
    assert recorder.done.wait(10.0)
    (_, request, tour, poses), = recorder.results
    assert len(tour.points) == 7 and tour.start == (1.0, 2.0, 0.3)
    assert poses[0] == pytest.approx([1.0, 2.0, 0.3]) and poses[-1] == pytest.approx(poses[0])
    assert svc.set_pose('start', (math.nan, 0.0, 0.0)).startswith('rejected')
    assert [s.level for s in recorder.statuses][:2] == ['warn', 'warn']


def test_a_queued_set_replaced_before_planning_is_told_so(service):
    svc, recorder = service({'time_limit': 2.0, 'seed': 1})
    sets = [np.random.default_rng(k).uniform(-5.0, 5.0, (30 + k, 2)) for k in range(3)]
    assert svc.submit(sets[0], 'map') == 'queued'
    deadline = time.perf_counter() + 10.0
    while not recorder.progress and time.perf_counter() < deadline:
        time.sleep(0.005)
    assert svc.submit(sets[1], 'map') == 'queued'
    assert svc.submit(sets[2], 'map') == 'queued'
    wait_idle(svc)
    messages = [(outcome(s), s.values['targets']) for s in recorder.statuses]
    assert ('cancelled: preempted by a newer target set before planning', '31') in messages
    assert ('cancelled: preempted by a newer target set', '30') in messages
    assert messages[-1] == ('planned', '32') and len(messages) == 3


def test_a_set_sharing_targets_with_the_last_tour_starts_from_it(service):
    """warm_start: a set one target larger is planned from the last tour; off: fresh."""
    svc, recorder = service({'time_limit': 0.5, 'seed': 1})
    points = np.random.default_rng(5).uniform(-6.0, 6.0, (40, 2))
    assert svc.submit(points, 'map') == 'queued'
    wait_idle(svc)
    grown = np.vstack([points, [[0.5, 0.5]]])
    assert svc.submit(grown, 'map') == 'queued'
    wait_idle(svc)
    assert svc.submit(grown[::-1], 'odom') == 'queued'
    wait_idle(svc)
    svc.set_parameters({'warm_start': False})
    assert svc.submit(grown[1:], 'map') == 'queued'
    wait_idle(svc)
    assert [s.values['initial'] for s in recorder.statuses] == [
        'fresh', 'warm: the last tour', 'fresh', 'fresh']
    # Each planned; a phase that the budget cut (LKH's child on a busy machine) says WARN.
    assert [s.level for s in recorder.statuses] == [
        'warn' if planned_warnings(s.message) else 'ok' for s in recorder.statuses]


def test_a_method_change_loads_in_the_background_and_switches_once_ready(service, monkeypatch):
    """Sets keep the warm method while the new one loads, then get the new one."""
    release = threading.Event()
    loaded = set()

    def slow_warm_up(method, model=None, on_compile=None):
        # A compile that lasts until released.
        release.wait(60.0)
        loaded.add(method)
        return 0.0

    monkeypatch.setattr(service_module, 'warm_up', slow_warm_up)
    monkeypatch.setattr(service_module, 'is_warm',
                        lambda method: method == 'awism-ea' or method in loaded)
    svc, recorder = service({'time_limit': 0.3, 'seed': 0})

    def planned_with(seed):
        count = len(recorder.statuses)
        assert svc.submit(random_instance(20, 1.0, seed=seed)) == 'queued'
        deadline = time.perf_counter() + 30.0
        while len(recorder.statuses) <= count and time.perf_counter() < deadline:
            time.sleep(0.005)
        return recorder.statuses[-1].values['method']

    assert planned_with(0) == 'awism-ea'
    svc.set_parameters({'method': 'wism-ea'})
    assert planned_with(1) == 'awism-ea'
    assert any('wism-ea is still loading' in message for _, message in recorder.logs)
    release.set()
    deadline = time.perf_counter() + 30.0
    while not any('method wism-ea ready' in message for _, message in recorder.logs) and \
            time.perf_counter() < deadline:
        time.sleep(0.005)
    assert planned_with(2) == 'wism-ea'


def test_bound_time_adds_a_proven_bound_after_the_plan(service):
    """bound_time: a second status holds a lower bound no longer than the planned tour."""
    svc, recorder = service({'time_limit': 0.5, 'bound_time': 1.0})
    points = random_instance(15, 1.0, seed=3)
    svc.submit(points, 'map')
    assert recorder.done.wait(30.0)
    wait_idle(svc)
    planned, bounded = recorder.statuses
    assert (outcome(planned), bounded.message) == ('planned', 'bounded')
    cost = recorder.results[0][2].cost
    value = float(bounded.values['dtsp_lower_bound'])
    assert 0.0 < value <= cost
    assert float(bounded.values['optimality_gap']) == pytest.approx(cost / value - 1.0,
                                                                    rel=1e-6)
    # Vehicle plans are not bounded: one status only.
    svc.set_parameters({'end': 'open'})
    svc.submit(points, 'map')
    wait_idle(svc)
    assert [outcome(s) for s in recorder.statuses[2:]] == ['planned']


# A service whose warm-up finds numba's cache lacking (its probe is made to miss: the
# kernels are all there, so the warm-up, which has no record either, takes seconds, not a
# compile's minute): the first set gets a first-aid path, then the method plans it again.
# Prints every status and log line.
_WITHOUT_RECORD = r"""
import json, threading, time
import numpy as np
from wism_planner import kernel_cache
from wism_planner.service import PlanningService

precompile = kernel_cache.precompile
def missing(method, path=kernel_cache.HINTS, on_compile=None, **options):
    on_compile()
    return precompile(method, path, **options)
kernel_cache.precompile = missing

statuses, logs = [], []
two = threading.Event()
def on_status(status):
    statuses.append([status.level, status.message, status.values.get('method'),
                     status.values.get('targets'), float(status.values['cost'])])
    if len(statuses) == 2:
        two.set()
service = PlanningService({'time_limit': 0.5, 'seed': 1}, on_status=on_status,
                          on_log=lambda level, message: logs.append([level, message]))
service.start()
while not service.ready:
    time.sleep(0.01)
service.submit(np.random.default_rng(2).uniform(0.0, 6.0, (30, 2)))
two.wait(120.0)
service.shutdown()
print(json.dumps({'statuses': statuses, 'logs': logs}))
"""


def test_a_set_planned_first_aid_is_planned_again_once_the_method_is_warm(tmp_path):
    """First-aid while the method would compile, then the same set by the method, unasked."""
    env = dict(os.environ, WISM_PLANNER_CACHE_DIR=str(tmp_path))
    result = subprocess.run([sys.executable, '-c', _WITHOUT_RECORD], capture_output=True,
                            text=True, timeout=600, env=env)
    assert result.returncode == 0, result.stderr
    report = json.loads(result.stdout.strip().splitlines()[-1])
    first, second = report['statuses']
    assert first[:4] == ['warn', 'planned (1 warnings)', 'first-aid', '30']
    assert second[2:4] == ['awism-ea', '30'] and second[0] == \
        ('warn' if planned_warnings(second[1]) else 'ok')
    messages = [message for _, message in report['logs']]
    assert any(message.startswith('ready: first-aid paths until awism-ea') for message in
               messages)
    assert any('again with awism-ea: its path was first-aid' in message for message in
               messages)
