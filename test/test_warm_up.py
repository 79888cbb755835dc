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
After warm_up, no request of any shape compiles a kernel: numba's own record says so.

Both ways of warming up: by planning every branch, and from the warm-up record that a
warm-up writes when numba's cache held every kernel.
"""

import ast
import concurrent.futures
import importlib
import json
import os
from pathlib import Path
import pickle
import pkgutil
import subprocess
import sys

from numba.core.registry import CPUDispatcher
import numpy as np
import pytest

import wism_planner
from wism_planner import dubins_length, kernel_cache
from wism_planner.solver import METHODS

# Runs in a fresh process: warm_up alone, then a battery of requests; prints the kernels
# whose compiled signatures changed in between (numba's dispatchers keep the record),
# whether the warm-up compiled any kernel and whether it loaded the warm-up record.
_BATTERY = r"""
import importlib, json, logging, pkgutil, sys
import numba, numpy as np
import wism_planner
from wism_planner import plan_tour
from wism_planner.problem import tolerance_intervals
from wism_planner.solver import warm_up

class Messages(logging.Handler):
    seen = []
    def emit(self, record):
        self.seen.append(record.getMessage())

logger = logging.getLogger('wism_planner')
logger.setLevel(logging.DEBUG)
logger.addHandler(Messages())

def signatures():
    out = {}
    for info in pkgutil.iter_modules(wism_planner.__path__):
        module = importlib.import_module('wism_planner.' + info.name)
        for name, value in vars(module).items():
            if isinstance(value, numba.core.registry.CPUDispatcher):
                out[info.name + '.' + name] = len(value.signatures)
    return out

method = sys.argv[1]
warm_up(method)
compiled = any(sum(value.stats.cache_misses.values())
               for module in list(sys.modules.values()) for value in vars(module).values()
               if isinstance(value, numba.core.registry.CPUDispatcher))
recorded = any('from the warm-up record' in message for message in Messages.seen)
before = signatures()
rng = np.random.default_rng(11)
for n in (1, 2, 3, 5, 8, 9, 40):
    points = rng.uniform(0.0, 2.0 * n ** 0.5, (n, 2))
    headings = rng.uniform(0.0, 6.0, n)
    for keywords in ({}, {'start': (0.5, 0.5, 1.0)}, {'end': 'open'},
                     {'start': (0.0, 0.0, 1.0), 'end': (2.0, 2.0, 2.0)},
                     {'heading_intervals': tolerance_intervals(headings, 0.3)},
                     {'heading_intervals': tolerance_intervals(headings, 0.0)}):
        tour = plan_tour(points, time_limit=0.05, method=method, **keywords)
        tour.sample(0.2)
    plan_tour(np.vstack([points, points[:2]]), time_limit=0.05, method=method)
    if method == 'awism-ea' and n > 1:
        plan_tour(points[1:], time_limit=0.05, initial=tour)
after = signatures()
print(json.dumps({'changed': {k: [before.get(k), v] for k, v in after.items()
                              if before.get(k) != v},
                  'compiled': compiled, 'recorded': recorded}))
"""


def _warm_up_runs(method, record_dir):
    """
    Run the battery in fresh processes on a private record directory until one loads it.

    A cold numba cache: the first run compiles, the second writes the record, the third
    loads it.  Returns the runs' reports, or the failing run's stderr.
    """
    env = dict(os.environ, WISM_PLANNER_CACHE_DIR=str(record_dir))
    runs = []
    while len(runs) < 3 and not (runs and runs[-1]['recorded']):
        result = subprocess.run([sys.executable, '-c', _BATTERY, method], capture_output=True,
                                text=True, timeout=600, env=env)
        if result.returncode != 0:
            return result.stderr
        runs.append(json.loads(result.stdout.strip().splitlines()[-1]))
    return runs


@pytest.fixture(scope='module')
def warm_up_runs(tmp_path_factory):
    """Every method's runs, two methods at a time (one a core: the runs are CPU-bound)."""
    with concurrent.futures.ThreadPoolExecutor(max_workers=2) as pool:
        futures = {method: pool.submit(_warm_up_runs, method, tmp_path_factory.mktemp(method))
                   for method in METHODS}
        return {method: future.result() for method, future in futures.items()}


@pytest.mark.parametrize('method', METHODS)
def test_no_request_compiles_after_the_warm_up(method, warm_up_runs):
    """
    Fresh processes: warmed up by planning, then by the record; nothing compiles after.

    A warm-up that compiled nothing writes the record; the next process must load it.
    """
    runs = warm_up_runs[method]
    assert isinstance(runs, list), runs
    assert runs[-1]['recorded'], runs
    for earlier, later in zip(runs, runs[1:]):
        assert not earlier['recorded']
        if not earlier['compiled']:
            assert later['recorded'], runs
    assert all(run['changed'] == {} for run in runs), runs


@pytest.mark.parametrize('content', [b'', b'not a pickle',
                                     pickle.dumps({'key': 'other sources', 'signatures': {}}),
                                     pickle.dumps({'key': None})],
                         ids=['empty', 'garbage', 'other-key', 'no-signatures'])
def test_a_broken_or_stale_record_is_not_used(content, tmp_path, monkeypatch):
    """Whatever the record file holds, load says False (the caller then plans)."""
    monkeypatch.setenv('WISM_PLANNER_CACHE_DIR', str(tmp_path))
    assert kernel_cache.load('awism-ea', False) is False
    kernel_cache._path('awism-ea', False).write_bytes(content)
    assert kernel_cache.load('awism-ea', False) is False


def test_an_unwritable_record_directory_costs_nothing(tmp_path, monkeypatch):
    """A record directory that cannot be created costs only the saving; a writable one works."""
    # A kernel called from Python, so that there is a signature to write down.
    assert dubins_length((0.0, 0.0, 0.0), (3.0, 0.0, 0.0)) == pytest.approx(3.0)
    blocker = tmp_path / 'file'
    blocker.write_text('')
    monkeypatch.setenv('WISM_PLANNER_CACHE_DIR', str(blocker / 'records'))
    kernel_cache.record('awism-ea', False)
    assert kernel_cache.load('awism-ea', False) is False
    monkeypatch.setenv('WISM_PLANNER_CACHE_DIR', str(tmp_path / 'records'))
    kernel_cache.record('awism-ea', False)
    assert kernel_cache.load('awism-ea', False) is True


def _literal_calls(module) -> list:
    """Return 'kernel -> callee(argument)' where a kernel passes a constant on to a kernel."""
    kernels = {name for name, value in vars(module).items() if isinstance(value, CPUDispatcher)}
    # Module-level ints, bools and arrays: a kernel sees them as constants (an array
    # read-only), so passing one on specialises the callee like a literal does.
    constants = {name for name, value in vars(module).items()
                 if isinstance(value, (bool, int, np.ndarray)) and name not in kernels}
    found = []
    for function in ast.parse(Path(module.__file__).read_text()).body:
        if not isinstance(function, ast.FunctionDef) or function.name not in kernels:
            continue
        for call in ast.walk(function):
            if not (isinstance(call, ast.Call) and isinstance(call.func, ast.Name) and
                    call.func.id in kernels):
                continue
            if vars(module)[call.func.id].targetoptions.get('inline', 'never') != 'never':
                continue  # inlined: its body is specialised inside the caller anyway
            for argument in [*call.args, *(keyword.value for keyword in call.keywords)]:
                if isinstance(argument, ast.Constant) and isinstance(argument.value, int) or \
                        isinstance(argument, ast.Name) and argument.id in constants:
                    found.append(f'{module.__name__}:{call.lineno}: {function.name} -> '
                                 f'{call.func.id}({ast.unparse(argument)})')
    return found


def test_no_kernel_passes_a_literal_to_another():
    """
    A constant passed from one kernel to another makes numba compile the callee again.

    numba types a constant (or a module-level int or bool) as a Literal and specialises
    the callee, and all it calls, on its value (its "Notes on Literal Types"); the same
    callee called from Python, or with a variable, compiles once more: before this
    check, 11 such calls cost 12 s of awism-ea's and 7 s of wiris-ea's cold start
    (benchmarks/compile.py).  ``bool(False)``, ``int(0)`` pass a run-time value.
    """
    found = []
    for info in pkgutil.iter_modules(wism_planner.__path__):
        found += _literal_calls(importlib.import_module(f'wism_planner.{info.name}'))
    assert not found, '\n'.join(found)
