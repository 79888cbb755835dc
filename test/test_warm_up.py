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
import importlib
import itertools
import json
import os
from pathlib import Path
import pickle
import pkgutil
import shutil
import subprocess
import sys

from numba.core.registry import CPUDispatcher
import numpy as np
import pytest

import wism_planner
from wism_planner import dubins_length, kernel_cache
from wism_planner.solver import METHODS

# Under pytest-xdist (--dist loadgroup) one worker runs the whole module, so that the
# warm-up runs below, every method's, happen once.
pytestmark = pytest.mark.xdist_group('warm_up')

# For the scripts below: each package kernel's compiled signatures (argument types'
# reprs), by 'module:name', as numba's dispatchers hold them.
_SIGNATURES = r"""
import importlib, pkgutil
import numba
import wism_planner

def signatures():
    out = {}
    for info in pkgutil.iter_modules(wism_planner.__path__):
        module = importlib.import_module('wism_planner.' + info.name)
        for value in vars(module).values():
            if isinstance(value, numba.core.registry.CPUDispatcher):
                name = value.py_func.__module__ + ':' + value.py_func.__qualname__
                out[name] = [[repr(t) for t in signature] for signature in value.signatures]
    return out
"""

# For the scripts below: per size, random points and every end mode and interval shape of
# a request on them (the points and headings drawn from ``rng`` first, size by size).
_SHAPES = r"""
from wism_planner.problem import tolerance_intervals

def shapes(rng, sizes):
    for n in sizes:
        points = rng.uniform(0.0, 2.0 * n ** 0.5, (n, 2))
        headings = rng.uniform(0.0, 6.0, n)
        yield points, ({}, {'start': (0.5, 0.5, 1.0)}, {'end': 'open'},
                       {'start': (0.0, 0.0, 1.0), 'end': (2.0, 2.0, 2.0)},
                       {'heading_intervals': tolerance_intervals(headings, 0.3)},
                       {'heading_intervals': tolerance_intervals(headings, 0.0)})
"""

# Runs each method's battery (argv: a folder for the records, the methods) in fresh
# processes: forks of one that imported the package and loaded no kernel (an interpreter
# and the imports cost ~1 CPU-s a process; there are ~18), two at a time (the runs are
# CPU-bound), each method's one after another on its own record directory until one loads
# the record: the first warms up by planning and writes the record, the next loads it (a
# first run that compiled, on a cold numba cache, writes none; the second then writes it).
# A run: warm_up alone, then a battery of requests; it reports the kernels whose compiled
# signatures changed in between (numba's dispatchers keep the record), the functions numba
# compiled during the battery (its compile events: these also see the object-mode blocks
# inside kernels, which no dispatcher's signatures show), whether the warm-up compiled any
# kernel, whether it loaded the warm-up record, and the signatures held at the end.
# Prints every method's runs, or the failing run's traceback.
_BATTERIES = _SIGNATURES + _SHAPES + r"""
import json, logging, os, sys, traceback
import numba, numba.core.event, numpy as np
from wism_planner import plan_tour
from wism_planner.solver import warm_up

def kernels():
    # Every numba kernel of every module loaded, the package's and others'.
    return [value for module in list(sys.modules.values()) for value in vars(module).values()
            if isinstance(value, numba.core.registry.CPUDispatcher)]

def battery(method):
    seen = []
    class Messages(logging.Handler):
        def emit(self, record):
            seen.append(record.getMessage())
    logger = logging.getLogger('wism_planner')
    logger.setLevel(logging.DEBUG)
    logger.addHandler(Messages())
    warm_up(method)
    compiled = any(sum(kernel.stats.cache_misses.values()) for kernel in kernels())
    recorded = any('from the warm-up record' in message for message in seen)
    before = signatures()
    rng = np.random.default_rng(11)
    with numba.core.event.install_recorder('numba:compile') as compile_events:
        for points, variants in shapes(rng, (1, 2, 3, 5, 8, 9, 40)):
            for keywords in variants:
                tour = plan_tour(points, time_limit=0.05, method=method, **keywords)
                tour.sample(0.2)
            plan_tour(np.vstack([points, points[:2]]), time_limit=0.05, method=method)
            if method == 'awism-ea' and len(points) > 1:
                plan_tour(points[1:], time_limit=0.05, initial=tour)
    after = signatures()
    battery_compiles = sorted({event.data['dispatcher'].py_func.__qualname__
                               for _, event in compile_events.buffer})
    return {'changed': {k: [before.get(k), v] for k, v in after.items()
                        if before.get(k) != v},
            'battery_compiles': battery_compiles,
            'compiled': compiled, 'recorded': recorded, 'held': after}

def start(method, records, report):
    pid = os.fork()
    if pid == 0:
        code = 0
        try:
            os.environ['WISM_PLANNER_CACHE_DIR'] = records
            result = battery(method)
        except BaseException:
            result, code = traceback.format_exc(), 1
        with open(report, 'w') as stream:
            json.dump(result, stream)
        os._exit(code)
    return pid

# Every module, as a battery's signatures() imports them after its warm-up, but the node's:
# rclpy starts two threads at import, which a fork would leave holding whatever they held.
# No kernel loaded, so that each fork starts as a fresh process would.
for info in pkgutil.iter_modules(wism_planner.__path__):
    if info.name != 'node':
        importlib.import_module('wism_planner.' + info.name)
assert not any(kernel.signatures for kernel in kernels())
folder, methods = sys.argv[1], sys.argv[2:]
pending = [(method, os.path.join(folder, method)) for method in methods]
runs = {method: [] for method in methods}
running = {}
while pending or running:
    while pending and len(running) < 2:
        method, records = pending.pop(0)
        report = os.path.join(folder, f'{method}-{len(runs[method])}.json')
        running[start(method, records, report)] = method, records, report
    pid, status = os.wait()
    method, records, report = running.pop(pid)
    result = f'wait status {status}'
    if os.path.exists(report):  # not where the run died before it could write
        with open(report) as stream:
            result = json.load(stream)
    if status != 0 or not isinstance(result, dict):
        runs[method] = result
        continue
    runs[method].append(result)
    if len(runs[method]) < 3 and not result['recorded']:
        pending.append((method, records))
print(json.dumps(runs))
"""


@pytest.fixture(scope='module')
def warm_up_runs(tmp_path_factory):
    """Every method's runs (see _BATTERIES), or the failing run's traceback."""
    folder = tmp_path_factory.mktemp('records')
    result = subprocess.run([sys.executable, '-c', _BATTERIES, str(folder), *METHODS],
                            capture_output=True, text=True, timeout=900)
    assert result.returncode == 0, result.stderr
    return json.loads(result.stdout.strip().splitlines()[-1])


@pytest.mark.parametrize('method', METHODS)
def test_no_request_compiles_after_the_warm_up(method, warm_up_runs):
    """
    Fresh processes: warmed up by planning, then by the record; nothing compiles after.

    A warm-up that compiled nothing writes the record; the next process must load it.
    Nothing: no kernel gains a signature, and numba compiles nothing else either (an
    object-mode block inside a kernel compiles at its first run in a process).
    """
    runs = warm_up_runs[method]
    assert isinstance(runs, list), runs
    assert runs[-1]['recorded'], runs
    for earlier, later in zip(runs, runs[1:]):
        assert not earlier['recorded']
        if not earlier['compiled']:
            assert later['recorded'], runs
    assert all(run['changed'] == {} for run in runs), runs
    assert all(run['battery_compiles'] == [] for run in runs), \
        [run['battery_compiles'] for run in runs]


@pytest.mark.parametrize('method', METHODS)
def test_the_shipped_hints_hold_every_signature_a_method_reaches(method, warm_up_runs):
    """
    kernels.json lists what numba's dispatchers hold after the warm-up and the battery.

    Otherwise a cold start compiles the missing kernels in one process: after changing
    a kernel's signature, run `python benchmarks/compile.py --write-hints`.
    """
    runs = warm_up_runs[method]
    assert isinstance(runs, list), runs
    hinted = {(entry['kernel'], tuple(signature))
              for entry in kernel_cache._hinted(method)
              for signature in entry['signatures']}
    held = {(kernel, tuple(signature)) for run in runs
            for kernel, signatures in run['held'].items() for signature in signatures}
    assert held and held <= hinted, sorted(held - hinted)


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


# Imports a copy of the package (argv[1]) by its location: an editable install's finder
# would win over PYTHONPATH.
_IMPORT_COPY = (
    'import importlib.util, sys\n'
    "spec = importlib.util.spec_from_file_location('wism_planner', sys.argv[1] + "
    "'/__init__.py', submodule_search_locations=[sys.argv[1]])\n"
    "sys.modules['wism_planner'] = importlib.util.module_from_spec(spec)\n"
    "spec.loader.exec_module(sys.modules['wism_planner'])\n")


def _package_copy(tmp_path) -> Path:
    """Copy the package's files (no caches) under tmp_path; return the copy's directory."""
    copy = tmp_path / 'other' / 'wism_planner'
    shutil.copytree(Path(wism_planner.__file__).parent, copy,
                    ignore=shutil.ignore_patterns('__pycache__'))
    return copy


def _run_in_copy(script, copy, tmp_path) -> str:
    """Run ``script`` on the package ``copy`` (its numba cache in tmp_path); its stdout."""
    environment = {**os.environ, 'NUMBA_CACHE_DIR': str(tmp_path / 'numba')}
    result = subprocess.run([sys.executable, '-c', _IMPORT_COPY + script, str(copy)],
                            env=environment, capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr
    return result.stdout


def test_a_changed_callee_in_another_module_compiles_its_callers_again(tmp_path):
    """
    A kernel's cache is keyed by its own file in numba, but its code holds its callees'.

    In a copy of the package, dtp.clamp_heading (which calls dubins._mod2pi) is cached;
    then only dubins.py changes (_mod2pi turned by 1000 rad): the caller must compute
    with the new callee, not load the old one.  Unchanged sources load from the cache.
    """
    copy = _package_copy(tmp_path)
    script = ('from wism_planner import dtp\n'
              'print(dtp.clamp_heading(0.5, 0.0, 1.0), '
              'sum(dtp.clamp_heading.stats.cache_hits.values()))\n')

    def run():
        value, hits = _run_in_copy(script, copy, tmp_path).split()
        return float(value), int(hits)

    # 0.5 lies in the interval [0, 1]: it is returned as it is.
    assert run() == (0.5, 0)
    assert run() == (0.5, 1)
    with open(copy / 'dubins.py', 'a') as stream:
        stream.write('\n\n@nb.njit(cache=True)\ndef _mod2pi(x):\n    return x + 1000.0\n')
    # Now 1000.5 rad past the interval's start: clamped to its nearer end, 0.
    assert run() == (0.0, 0)


def test_another_install_keeps_its_own_record(tmp_path, monkeypatch):
    """A copy of the package with other sources, sharing the record directory, leaves ours."""
    records = tmp_path / 'records'
    monkeypatch.setenv('WISM_PLANNER_CACHE_DIR', str(records))
    assert dubins_length((0.0, 0.0, 0.0), (3.0, 0.0, 0.0)) == pytest.approx(3.0)
    kernel_cache.record('awism-ea', False)
    copy = _package_copy(tmp_path)
    with open(copy / 'etsp.py', 'a') as stream:
        stream.write('# another version\n')
    _run_in_copy('import numpy as np\n'
                 'from wism_planner import etsp, kernel_cache\n'
                 'assert kernel_cache.__file__.startswith(sys.argv[1]), kernel_cache.__file__\n'
                 'etsp._dist(np.zeros((2, 2)), 0, 1)\n'
                 "kernel_cache.record('awism-ea', False)\n", copy, tmp_path)
    assert len(list(records.iterdir())) == 2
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
    the callee, and all it calls, on its value (its "Notes on Literal Types"; a
    module-level array is a read-only constant, another signature); the same
    callee called from Python, or with a variable, compiles once more: before this
    check, 11 such calls cost 12 s of awism-ea's and 7 s of wiris-ea's cold start
    (benchmarks/compile.py).  ``bool(False)``, ``int(0)`` pass a run-time value.
    """
    found = []
    for info in pkgutil.iter_modules(wism_planner.__path__):
        found += _literal_calls(importlib.import_module(f'wism_planner.{info.name}'))
    assert not found, '\n'.join(found)


# A fresh process on an empty cache: precompile the hinted kernels, then load each in this
# process; prints whether children compiled, how many signatures compiled here after,
# per entry, all that numba counts as compiled here (its dispatchers' cache misses) and
# what compiled_here says of them.
_PRECOMPILE = r"""
import json, sys
from pathlib import Path
from wism_planner import kernel_cache
hints, method = Path(sys.argv[1]), sys.argv[2]
compiled = kernel_cache.precompile(method, hints)
again = kernel_cache.precompile(method, hints)
here = []
for entry in kernel_cache._hinted(method, hints):
    try:
        here.append(kernel_cache._compile_entry(entry))
    except AttributeError:
        here.append(None)
print(json.dumps({'compiled': compiled, 'again': again, 'here': here,
                  'misses': kernel_cache.cache_misses(),
                  'compiled_here': kernel_cache.compiled_here()}))
"""


def _precompile_run(hints, tmp_path, processes='2', method='awism-ea', script=_PRECOMPILE):
    """Run ``script`` (_PRECOMPILE) on tmp_path's cache, empty at first; return its report."""
    cache = tmp_path / 'cache'
    cache.mkdir(exist_ok=True)
    env = dict(os.environ, NUMBA_CACHE_DIR=str(cache), WISM_PLANNER_CACHE_DIR=str(cache),
               WISM_PLANNER_COMPILE_PROCESSES=processes)
    result = subprocess.run([sys.executable, '-c', script, str(hints), method], env=env,
                            capture_output=True, text=True, timeout=600)
    assert result.returncode == 0, result.stderr
    return json.loads(result.stdout.strip().splitlines()[-1])


def _cheapest(entries, count=4):
    """
    Return the ``count`` cheapest entries that take arguments, in the file's order.

    Only kernels that call no other kernel: compiling one compiles nothing else.
    """
    for entry in entries:
        importlib.import_module(entry['kernel'].partition(':')[0])
    callees = kernel_cache._callees()
    picked = sorted((entry for entry in entries
                     if entry['signatures'][0] and not callees.get(entry['kernel'])),
                    key=lambda entry: entry['seconds'])[:count]
    return [entry for entry in entries if entry in picked]


def _small_hints(tmp_path, extra=()):
    """Write the cheapest awism-ea hints, then ``extra`` entries; return the path."""
    entries = kernel_cache._hinted('awism-ea')
    cheap = _cheapest(entries)
    path = tmp_path / 'kernels.json'
    path.write_text(json.dumps({'kernels': [*cheap[:2], *extra, *cheap[2:]]}))
    return path


def test_children_compile_what_an_empty_cache_lacks(tmp_path):
    """
    Children compile the hinted kernels into the empty cache; this process only loads them.

    numba's own statistics judge it: after precompile, no hinted signature is a cache
    miss here; on the now warm cache precompile starts no children.  Two methods asked
    for together (half the kernels another method's alone) share the children.
    """
    cheap = _cheapest(kernel_cache._hinted('awism-ea'))
    path = tmp_path / 'kernels.json'
    path.write_text(json.dumps({'kernels': [*cheap[:2], *(dict(entry, methods=['other'])
                                                          for entry in cheap[2:])]}))
    report = _precompile_run(path, tmp_path, method='awism-ea,other')
    assert report['compiled'] is True and report['again'] is False
    # One entry is the probe, compiled here before; the children compiled the rest.
    assert report['here'] == [0, 0, 0, 0], report
    # So the probe is all that compiled here, and a warm-up after it may write its record.
    assert report['misses'] >= 1 and report['compiled_here'] == 0, report


# Compiles, in this process alone, the hints shared with another method than argv[2].
_WARM_SHARED = r"""
import json, sys
from pathlib import Path
from wism_planner import kernel_cache
hints, method = Path(sys.argv[1]), sys.argv[2]
shared = [entry for entry in kernel_cache._hinted(method, hints) if len(entry['methods']) > 1]
print(json.dumps([kernel_cache._compile_entry(entry) for entry in shared]))
"""


def test_a_cache_that_another_method_warmed_compiles_on_the_children_too(tmp_path):
    """
    The cache holds the kernels a method shares, not its own: children compile those.

    Before, the cheapest (shared) kernel loaded and the rest compiled in the warm-up.
    """
    entries = _cheapest(kernel_cache._hinted('awism-ea'))
    shared = [dict(entry, methods=['other', 'mine'], seconds=0.01) for entry in entries[:2]]
    own = [dict(entry, methods=['mine'], seconds=0.1) for entry in entries[2:4]]
    path = tmp_path / 'kernels.json'
    path.write_text(json.dumps({'kernels': [*shared, *own]}))
    assert sum(_precompile_run(path, tmp_path, method='mine', script=_WARM_SHARED)) > 0
    report = _precompile_run(path, tmp_path, method='mine')
    assert report['compiled'] is True and report['again'] is False
    # The shared kernels load, one own kernel probes, the children compile the other.
    assert report['here'] == [0, 0, 0, 0], report


@pytest.mark.parametrize('seed', range(5))
def test_a_chain_of_callers_is_timed_by_its_longest_path(seed):
    """Brute force: the most seconds over every sequence of kernels each calling the last."""
    rng = np.random.default_rng(seed)
    names = [f'kernel{k}' for k in range(6)]
    entries = [{'kernel': name, 'seconds': float(rng.uniform(0.1, 2.0))} for name in names]
    # Kernel k calls only kernels before it (a call graph without cycles).
    waits = [{names[j] for j in range(k) if rng.random() < 0.4} for k in range(6)]
    chains = kernel_cache._chain_seconds(entries, waits)
    for start in range(6):
        best = 0.0
        for size in range(1, 7):
            for path in itertools.permutations(range(6), size):
                if path[0] == start and all(names[a] in waits[b]
                                            for a, b in zip(path, path[1:])):
                    best = max(best, sum(entries[k]['seconds'] for k in path))
        assert chains[start] == pytest.approx(best, rel=1e-12)


def test_kernels_that_call_each_other_still_get_a_chain():
    entries = [{'kernel': 'a', 'seconds': 1.0}, {'kernel': 'b', 'seconds': 2.0}]
    chains = kernel_cache._chain_seconds(entries, [{'b'}, {'a'}])
    # Each chain holds its own kernel, no kernel twice.
    assert 1.0 <= chains[0] <= 3.0 and 2.0 <= chains[1] <= 3.0


def test_a_failing_child_or_one_process_costs_only_the_speed_up(tmp_path):
    """A broken entry is left to the warm-up; one process, or no hints, compiles in place."""
    broken = {'kernel': 'wism_planner.dubins:no_such_kernel', 'signatures': [['float64']],
              'seconds': 1.0, 'methods': ['awism-ea']}
    report = _precompile_run(_small_hints(tmp_path, [broken]), tmp_path)
    assert report['compiled'] is True
    # Every real entry was compiled by a child, loaded here; the broken one fails here too.
    assert report['here'] == [0, 0, None, 0, 0], report
    assert report['compiled_here'] == 0, report
    single = tmp_path / 'single'
    single.mkdir()
    report = _precompile_run(_small_hints(single), single, processes='1')
    assert report['compiled'] is False and sum(report['here']) > 0
    # What compiled here after the probe is this process's own: no record after it.
    assert report['compiled_here'] == sum(report['here']) < report['misses'], report
    missing = tmp_path / 'missing'
    missing.mkdir()
    report = _precompile_run(missing / 'kernels.json', missing)
    assert report == {'compiled': False, 'again': False, 'here': [], 'misses': 0,
                      'compiled_here': 0}


# A fresh process: bad plan_tour calls and a bad wism-plan command line; prints the
# errors and how many signatures numba's dispatchers hold after them (loaded or compiled).
_BAD_INPUT = _SIGNATURES + r"""
import json
import numpy as np
from wism_planner import plan_tour
from wism_planner.cli import plan_main

points = np.random.default_rng(0).uniform(0.0, 5.0, (12, 2))
errors = []
for keywords in ({'time_limit': -1.0}, {'time_limit': 1.0, 'method': 'no-such-method'},
                 {'time_limit': 1.0, 'turning_radius': 0.0},
                 {'time_limit': 1.0, 'start': (0.0, float('nan'), 0.0)},
                 {'time_limit': 1.0, 'population_size': -5}):
    try:
        plan_tour(points, **keywords)
    except ValueError as error:
        errors.append(str(error))
code = plan_main(['--random', '12', '--time-limit', '0', '--quiet'])
held = sum(len(held) for held in signatures().values())
print(json.dumps({'errors': errors, 'code': code, 'held': held}))
"""


def test_bad_input_is_refused_before_any_kernel_loads():
    """
    plan_tour and wism-plan check their arguments first: a cold start costs a bad call nothing.

    Before, the first call warmed the method up (tens of seconds on an empty cache) and
    only then said what was wrong.
    """
    result = subprocess.run([sys.executable, '-c', _BAD_INPUT], capture_output=True,
                            text=True, timeout=120)
    assert result.returncode == 0, result.stderr
    report = json.loads(result.stdout.strip().splitlines()[-1])
    names = ['time_limit', 'method', 'turning_radius', 'start', 'population_size']
    assert len(report['errors']) == len(names), report
    for name, error in zip(names, report['errors']):
        assert name in error, (name, error)
    assert report['code'] == 2 and report['held'] == 0, report
    assert 'time_limit' in result.stderr


# On an empty numba cache: first-aid plans of every shape, sampled, then a service that
# starts cold.  Prints the kernels compiled before the service (numba's events and
# statistics), the cache's files then, and what the service did.
_COLD = _SIGNATURES + _SHAPES + r"""
import json, os, sys, threading, time
import numba, numba.core.event, numpy as np
from wism_planner import kernel_cache
from wism_planner.service import PlanningService
from wism_planner.solver import first_aid_tour, is_warm

rng = np.random.default_rng(3)
with numba.core.event.install_recorder('numba:compile') as compile_events:
    for points, variants in shapes(rng, (1, 2, 3, 5, 12, 40)):
        for keywords in variants:
            tour = first_aid_tour(points, time_limit=0.5, **keywords)
            with kernel_cache.interpreting():
                tour.sample(0.2)
        first_aid_tour(np.vstack([points, points[:2]]), time_limit=0.5)
compiled = sorted({event.data['dispatcher'].py_func.__qualname__
                   for _, event in compile_events.buffer})
# (numba makes its folders when the kernels are defined; a compile writes files there.)
files = sorted(name for _, _, names in os.walk(os.environ['NUMBA_CACHE_DIR']) for name in names)
signatures_held = {name: held for name, held in signatures().items() if held}
statuses, done = [], threading.Event()
def on_status(status):
    statuses.append([status.level, status.message, status.values.get('method'),
                     float(status.values.get('elapsed', 'nan'))])
    done.set()
service = PlanningService({'time_limit': 1.0, 'seed': 1}, on_status=on_status)
started = time.perf_counter()
service.start()
while not service.ready:
    time.sleep(0.01)
ready = time.perf_counter() - started
warm_at_ready = is_warm('awism-ea')
service.submit(rng.uniform(0.0, 6.0, (30, 2)))
done.wait(30.0)
stopping = time.perf_counter()
service.shutdown()
print(json.dumps({'compiled': compiled, 'files': files, 'held': signatures_held,
                  'ready': ready, 'warm_at_ready': warm_at_ready, 'statuses': statuses,
                  'shutdown': time.perf_counter() - stopping}))
"""


def test_first_aid_plans_compile_nothing_and_a_cold_service_answers_with_them(tmp_path):
    """
    On an empty numba cache first-aid paths compile nothing; a service answers with them.

    numba judges the first part (every shape): no compile event, no signature held, no file
    in the cache.  The service is ready at once and plans a set first-aid while its method
    compiles.
    """
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path), WISM_PLANNER_CACHE_DIR=str(tmp_path))
    result = subprocess.run([sys.executable, '-c', _COLD], capture_output=True, text=True,
                            timeout=300, env=env)
    assert result.returncode == 0, result.stderr
    report = json.loads(result.stdout.strip().splitlines()[-1])
    assert report['compiled'] == [] and report['held'] == {} and report['files'] == []
    # Ready long before the compile could end (about a minute on two cores).
    assert report['warm_at_ready'] is False and report['ready'] < 20.0
    (level, message, method, elapsed), = report['statuses']
    assert (level, message, method) == ('warn', 'planned (1 warnings)', 'first-aid')
    assert elapsed <= 1.0 + 0.5
    assert report['shutdown'] < 10.0
