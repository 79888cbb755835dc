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
Instances every layer is tested on: the hard geometry outside the paper's box.

Run as a script (``python test/conftest.py``), it warms every method up: what a run of
the suite on every core does first (:func:`pytest_configure`).
"""

from concurrent.futures import ProcessPoolExecutor
import json
import logging
import os
import subprocess
import sys

import numpy as np
import pytest
from support import import_ray

from wism_planner.instances import (clustered_instance, collinear_instance, random_instance,
                                    survey_instance)
from wism_planner.threads import usable_cores

# name -> factory of (n, 2) points (turning radius 1 m).
HARD_INSTANCES = {
    'clusters at 0.01 rho': lambda: clustered_instance(6, 5, spacing=0.01, seed=1),
    'collinear at 0.01 rho': lambda: collinear_instance(7, spacing=0.01),
    'survey rows': lambda: survey_instance(6, 5),
    'very sparse': lambda: random_instance(30, 0.01, seed=2),
    'very dense': lambda: random_instance(60, 100.0, seed=3),
    'one point': lambda: np.zeros((1, 2)),
    'two points': lambda: np.array([[0.0, 0.0], [0.005, 0.0]]),
}


@pytest.fixture(params=list(HARD_INSTANCES))
def hard_instance(request) -> np.ndarray:
    """Each of :data:`HARD_INSTANCES` in turn (the test id names it)."""
    return HARD_INSTANCES[request.param]()


@pytest.fixture(scope='session')
def failure_file(tmp_path_factory):
    """
    Return the file through which tests make chunks fail (``training._injected_failure``).

    Named in the environment for the whole session, so that the processes and Ray
    workers started later, test after test, read the same file.
    """
    path = tmp_path_factory.mktemp('failures') / 'failures.json'
    os.environ['WISM_TEST_FAILURES'] = str(path)
    yield path
    del os.environ['WISM_TEST_FAILURES']


@pytest.fixture
def fail_chunks(failure_file):
    """Return fail(chunks, marks=None): those chunks raise (once each with marks) in this test."""
    def fail(chunks, marks=None):
        failure_file.write_text(json.dumps({'chunks': list(chunks),
                                            'marks': None if marks is None else str(marks)}))

    yield fail
    failure_file.unlink(missing_ok=True)


# The local Ray instance of the tests marked ``ray`` that run in a row, while it runs.
_RAY = []


@pytest.fixture
def ray_instance(failure_file):
    """
    Return the local Ray instance, started by the first of a row of Ray tests (~6 s).

    ``run_tasks`` uses a running instance as it is; the paper benchmark's test starts and
    stops its own, in its subprocess.  Under pytest-xdist the tests marked ``ray`` run in
    one worker, one after another, so test_cluster's and test_training's share one start
    (4.5 CPU-s); :func:`pytest_runtest_teardown` stops it after the last of the row:
    the tests after it check that no child process outlives them.
    """
    if not _RAY:
        ray = import_ray()
        ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False,
                 logging_level=logging.WARNING)
        _RAY.append(ray)
    return _RAY[0]


def pytest_runtest_teardown(item, nextitem):
    """Stop the Ray instance when the next test is none marked ``ray`` (or there is none)."""
    if _RAY and (nextitem is None or nextitem.get_closest_marker('ray') is None):
        _RAY.pop().shutdown()


def pytest_collection_modifyitems(items):
    """Run the tests marked ``ray`` in one pytest-xdist worker: they share its Ray instance."""
    for item in items:
        if item.get_closest_marker('ray') is not None:
            item.add_marker(pytest.mark.xdist_group('ray'))


def pytest_xdist_auto_num_workers(config):
    """
    ``-n auto``: a worker a core and one more (``PYTEST_XDIST_AUTO_NUM_WORKERS`` still rules).

    The node, Ray and command-line tests wait on their processes, which leaves a core idle
    with one worker a core (the suite on 2 cores: 196 s and 196 s with 3 workers, 221 s with
    2, in turn in one hour).
    """
    if 'PYTEST_XDIST_AUTO_NUM_WORKERS' in os.environ:
        return None
    return usable_cores() + 1


def pytest_configure(config):
    """
    Under pytest-xdist, warm every method up once, before the workers start.

    Each worker would otherwise compile what its first plans need: on an empty numba cache
    (CI) the workers would compile the same kernels side by side, each on every core.
    """
    if getattr(config.option, 'numprocesses', None) and not hasattr(config, 'workerinput'):
        subprocess.run([sys.executable, __file__], check=True, timeout=1800)


if __name__ == '__main__':
    from wism_planner import kernel_cache
    from wism_planner.solver import METHODS, warm_up
    # Every method's kernels on the same processes: no core waits for the next method.
    kernel_cache.precompile(','.join(METHODS))
    # Then the methods' warm-up plans (which write their records), on every core too: one
    # after another they took ~11 s of one core.
    with ProcessPoolExecutor(usable_cores()) as pool:
        list(pool.map(warm_up, METHODS))
