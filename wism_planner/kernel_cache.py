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
The record of the kernel signatures a method's warm-up reaches, kept beside numba's cache.

``warm_up`` plans tiny instances of every branch so that numba compiles, or loads from
its cache, every kernel signature a request can reach.  With every kernel in the cache
the plans still cost about 1.2 s of the 1.8 s.  A warm-up whose process compiled nothing
itself (every kernel loaded from the cache, or compiled there by :func:`precompile`'s
children) writes down the signatures that were called from Python; the next process
loads exactly those (``Dispatcher.compile`` reads numba's cache first) and runs two
of the plans only (see ``warm_up``).  A record is keyed by the package's sources and
by numba's and Python's versions: after any change the plans run again and write a new
one.

The records go to ``WISM_PLANNER_CACHE_DIR``, else ``NUMBA_CACHE_DIR``, else
``~/.cache/wism_planner`` (``$XDG_CACHE_HOME``), one per method, Python version and
install directory.  A directory that cannot be written only costs the saving.

On an empty cache (a fresh install, an upgrade), or one that another method warmed, the
kernels compile on every core first:
``kernels.json``, shipped beside this module, lists each method's kernel signatures in the
order a cold warm-up finished them (callees before callers), and child processes compile
them into numba's cache, each kernel after the kernels its source calls and the longest
chain of callers first, which the warm-up then loads.
``benchmarks/compile.py --write-hints`` writes the file; a child that fails only leaves its
kernels to the warm-up.

numba's own cache keys a kernel on its source file alone, though the kernel holds the
code of the kernels it calls from other modules; this package's kernels are keyed on all
of its sources instead (:func:`sources_digest`, by cache locators put first in numba's
list when the package is imported), so a changed callee compiles its callers again.

What cannot wait for a compile runs a kernel's own Python function instead
(:func:`interpreted`; :func:`runnable` inside :func:`interpreting`).
"""

import ast
import contextlib
import functools
import hashlib
import importlib
import json
import logging
import os
from pathlib import Path
import pickle
import subprocess
import sys
import tempfile
import threading
import types as python_types

import numba
from numba.core import caching, types
from numba.core.registry import CPUDispatcher
import numpy as np

from .threads import usable_cores

_LOGGER = logging.getLogger('wism_planner')
_PACKAGE = __name__.rpartition('.')[0]
HINTS = Path(__file__).with_name('kernels.json')
# Compiling processes at most: past the longest chain of callees more add little.
_MAX_PROCESSES = 8
_CHILD_EXIT_SECONDS = 5.0
# A record per install (its directory): two installs that share a record directory (a
# checkout beside a release) would otherwise overwrite each other's record at every start,
# and each would warm up by planning (1.9 s instead of 0.6 s).  An upgrade in place
# overwrites its own.
_PACKAGE_DIR = Path(__file__).resolve().parent
_INSTALL = hashlib.sha256(str(_PACKAGE_DIR).encode()).hexdigest()[:12]


# Interpreted copies of kernels (see interpreted()), and the threads that run them.
_INTERPRETED = {}
# Signatures the cache probes of precompile compiled in this process.
_PROBE_MISSES = [0]
_INTERPRETING = threading.local()


def record_dir() -> Path:
    """Return the directory of the warm-up records."""
    for variable in ('WISM_PLANNER_CACHE_DIR', 'NUMBA_CACHE_DIR'):
        if os.environ.get(variable):
            return Path(os.environ[variable])
    base = os.environ.get('XDG_CACHE_HOME') or Path.home() / '.cache'
    return Path(base) / 'wism_planner'


def _package_modules() -> list:
    """Return (name, module) of this package's loaded modules."""
    return [(name, module) for name, module in list(sys.modules.items())
            if module is not None and name.startswith(_PACKAGE + '.')]


def _dispatchers() -> dict:
    """Return this package's loaded kernels by 'module:name'."""
    found = {}
    for module_name, module in _package_modules():
        for name, value in list(vars(module).items()):
            if isinstance(value, CPUDispatcher) and value.py_func.__module__ == module_name:
                found[f'{module_name}:{name}'] = value
    return found


def cache_misses() -> int:
    """Return how many kernel signatures this process has compiled (not loaded) so far."""
    return sum(sum(kernel.stats.cache_misses.values()) for kernel in _dispatchers().values())


def compiled_here() -> int:
    """
    Return how many kernel signatures this process has compiled, the cache probes' aside.

    The probes (see :func:`precompile`) compile only the cheapest hinted kernels, here,
    to find out whether numba's cache lacks a method's kernels; the children compile
    the rest.  So 0 means that every kernel called from Python so far was loaded from
    numba's cache, or compiled there by the children.
    """
    return cache_misses() - _PROBE_MISSES[0]


@functools.lru_cache(maxsize=None)
def sources_digest() -> bytes:
    """Return a digest of the package's Python sources (their names and contents)."""
    digest = hashlib.sha256()
    for source in sorted(_PACKAGE_DIR.glob('*.py')):
        digest.update(source.name.encode() + b'\0' + source.read_bytes())
    return digest.digest()


def _package_locator(base: type) -> type:
    """
    Return numba's cache locator ``base``, for this package's kernels, stamped by all sources.

    numba keys a kernel's cache on its own source file only, yet a cached kernel holds
    the code of every kernel it calls: after a change to a callee in another module (a
    checkout's ``git pull``) its callers would load the old callee's code.  Stamped by
    every source of the package, any change compiles every kernel again.
    """
    class PackageLocator(base):

        package_dir = _PACKAGE_DIR

        @classmethod
        def from_function(cls, py_func, py_file):
            if Path(py_file).resolve().parent != _PACKAGE_DIR:
                return None
            return super().from_function(py_func, py_file)

        def get_source_stamp(self):
            return sources_digest()

    PackageLocator.__name__ = PackageLocator.__qualname__ = f'Package{base.__name__}'
    return PackageLocator


def _install_locators() -> None:
    """Put the package's locators first in numba's list (the kernels are defined after)."""
    # Public names since numba 0.59, underscored before.
    impl = getattr(caching, 'CacheImpl', None) or caching._CacheImpl
    if any(getattr(locator, 'package_dir', None) == _PACKAGE_DIR
           for locator in impl._locator_classes):
        return
    bases = [getattr(caching, name, None) or getattr(caching, '_' + name)
             for name in ('UserProvidedCacheLocator', 'InTreeCacheLocator',
                          'UserWideCacheLocator')]
    impl._locator_classes[:0] = [_package_locator(base) for base in bases]


_install_locators()


def _key(method: str, with_model: bool) -> str:
    digest = hashlib.sha256()
    for part in (method, str(with_model), numba.__version__, sys.version, sys.platform):
        digest.update(part.encode() + b'\0')
    digest.update(sources_digest())
    return digest.hexdigest()


def _path(method: str, with_model: bool) -> Path:
    model = '-model' if with_model else ''
    return record_dir() / (f'warm-up-{method}{model}-py{sys.version_info[0]}'
                           f'{sys.version_info[1]}-{_INSTALL}')


def record(method: str, with_model: bool) -> None:
    """Write down the signatures of this process's kernels for ``method``'s warm-up."""
    signatures = {name: list(kernel.signatures) for name, kernel in _dispatchers().items()
                  if kernel.signatures}
    if not signatures:
        return
    path = _path(method, with_model)
    temporary = None
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        with tempfile.NamedTemporaryFile('wb', dir=path.parent, delete=False) as stream:
            temporary = stream.name
            pickle.dump({'key': _key(method, with_model), 'signatures': signatures}, stream)
        os.replace(temporary, path)
    except OSError as error:
        _LOGGER.debug('no warm-up record written to %s: %s', path, error)
        if temporary is not None:
            Path(temporary).unlink(missing_ok=True)


def load(method: str, with_model: bool) -> bool:
    """
    Load the kernel signatures of ``method``'s record; False when there is none to load.

    False also for a record of other sources or versions, or one that cannot be read;
    the caller then warms up by planning.
    """
    path = _path(method, with_model)
    try:
        with open(path, 'rb') as stream:
            content = pickle.load(stream)
        if content['key'] != _key(method, with_model):
            return False
        kernels = _dispatchers()
        signatures = content['signatures']
        for name, kernel_signatures in signatures.items():
            module_name, _, attribute = name.partition(':')
            kernel = kernels.get(name)
            if kernel is None:
                kernel = getattr(importlib.import_module(module_name), attribute)
            for signature in kernel_signatures:
                kernel.compile(signature)
    except FileNotFoundError:
        return False
    except Exception as error:  # noqa: B902 - any broken record only costs the saving
        _LOGGER.debug('warm-up record %s not used: %r', path, error)
        return False
    _LOGGER.debug('loaded %d kernel signatures from the warm-up record %s',
                  sum(map(len, signatures.values())), path)
    return True


def interpreted(kernel: CPUDispatcher):
    """
    Return ``kernel``'s Python function, calling its callees' Python functions too.

    The same source as the kernel, run by the interpreter: nothing compiles, at about
    a hundredth of the speed (a Dubins length 70 us).  For the plans that must not wait
    for a compile (:func:`~wism_planner.solver.first_aid_tour`).  Only for kernels in
    the plain Python that numba compiles (no object-mode block, no intrinsic).
    """
    function = _INTERPRETED.get(kernel)
    if function is None:
        source = kernel.py_func
        namespace = dict(source.__globals__)
        function = python_types.FunctionType(source.__code__, namespace, source.__name__,
                                             source.__defaults__, source.__closure__)
        # Registered before its callees, which may call it back.
        _INTERPRETED[kernel] = function
        for name, value in source.__globals__.items():
            if isinstance(value, CPUDispatcher):
                namespace[name] = interpreted(value)
    return function


@contextlib.contextmanager
def interpreting():
    """
    Within the block, :func:`runnable` gives this thread interpreted kernels.

    numpy's floating-point warnings are off meanwhile: compiled, the kernels' 0 / 0 (a
    NaN that the next step selects away) says nothing either.
    """
    before = getattr(_INTERPRETING, 'active', False)
    _INTERPRETING.active = True
    try:
        with np.errstate(all='ignore'):
            yield
    finally:
        _INTERPRETING.active = before


def is_interpreting() -> bool:
    """Return whether this thread is inside :func:`interpreting`."""
    return getattr(_INTERPRETING, 'active', False)


def runnable(kernel: CPUDispatcher):
    """Return ``kernel``, or inside :func:`interpreting` its :func:`interpreted` copy."""
    return interpreted(kernel) if is_interpreting() else kernel


def write_hints(compiled: dict, path: Path = HINTS) -> None:
    """
    Write ``kernels.json`` from cold warm-ups: ``compiled[method]`` lists its package compiles.

    Each compile is (kernel 'module:name', argument types' reprs, own seconds), in the
    order they finished; a kernel's signatures stay together, at its first one.
    """
    kernels = {}
    for method, compiles in compiled.items():
        for kernel, signature, seconds in compiles:
            entry = kernels.setdefault(kernel, {'kernel': kernel, 'signatures': [],
                                                'seconds': 0.0, 'methods': []})
            if signature not in entry['signatures']:
                entry['signatures'].append(signature)
                entry['seconds'] = round(entry['seconds'] + seconds, 3)
            if method not in entry['methods']:
                entry['methods'].append(method)
    content = {'numba': numba.__version__, 'kernels': list(kernels.values())}
    path.write_text(json.dumps(content, indent=1) + '\n')


def compile_processes() -> int:
    """
    Return how many processes compile a cold cache: ``WISM_PLANNER_COMPILE_PROCESSES``.

    Unset (or not a positive integer): the cores this process may use, at most
    _MAX_PROCESSES; 1 compiles in the warm-up's own process alone.
    """
    try:
        wanted = int(os.environ.get('WISM_PLANNER_COMPILE_PROCESSES', ''))
    except ValueError:
        wanted = 0
    if wanted >= 1:
        return wanted
    return min(usable_cores(), _MAX_PROCESSES)


def _callees() -> dict:
    """Return, per package kernel 'module:name', the package kernels its source calls."""
    found = {}
    for module_name, module in _package_modules():
        names = vars(module)
        try:
            tree = ast.parse(Path(module.__file__).read_text())
        except (OSError, SyntaxError, TypeError):
            continue
        for function in tree.body:
            kernel = names.get(getattr(function, 'name', None))
            if not isinstance(kernel, CPUDispatcher):
                continue
            calls = found.setdefault(f'{module_name}:{function.name}', set())
            for node in ast.walk(function):
                if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and \
                        isinstance(names.get(node.func.id), CPUDispatcher):
                    callee = names[node.func.id].py_func
                    calls.add(f'{callee.__module__}:{callee.__qualname__}')
    return found


def _hinted(method: str, path: Path = HINTS) -> list:
    """
    Return ``method``'s entries of the hints file, in order; [] if it cannot be read.

    ``method``: a method, or several separated by commas (the entries of any of them).
    """
    wanted = set(method.split(','))
    try:
        content = json.loads(path.read_text())
        return [entry for entry in content['kernels'] if wanted & set(entry['methods'])]
    except (OSError, ValueError, KeyError, TypeError) as error:
        _LOGGER.debug('kernel hints %s not used: %r', path, error)
        return []


def _compile_entry(entry: dict) -> int:
    """Compile (or load) one hinted kernel's signatures; return how many compiled."""
    module_name, _, attribute = entry['kernel'].partition(':')
    kernel = getattr(importlib.import_module(module_name), attribute)
    namespace = {'__builtins__': {}, **vars(types)}
    before = sum(kernel.stats.cache_misses.values())
    for signature in entry['signatures']:
        kernel.compile(tuple(eval(argument, namespace) for argument in signature))
    return sum(kernel.stats.cache_misses.values()) - before


def _probes(entries: list) -> list:
    """
    Return the indices of the entries that probe the cache, in turn.

    The cheapest kernel first (an empty cache misses it at little cost), then the cheapest
    of those fewest methods share: a cache warmed by another method holds the shared
    kernels, not this method's own.
    """
    cheapest = min(range(len(entries)), key=lambda index: entries[index]['seconds'])
    own = min(range(len(entries)), key=lambda index: (len(entries[index]['methods']),
                                                      entries[index]['seconds']))
    return [cheapest] if own == cheapest else [cheapest, own]


def _chain_seconds(entries: list, waits: list) -> list:
    """
    Return per entry the compile seconds of its longest chain of hinted callers.

    The entry's own seconds included: its callers wait for it, theirs for them.
    """
    callers = {}
    for index, waited in enumerate(waits):
        for kernel in waited:
            callers.setdefault(kernel, []).append(index)
    chains = [None] * len(entries)

    def chain(index, visiting):
        if chains[index] is None:
            # A cycle (kernels that call each other) ends at the kernel seen twice.
            later = [chain(caller, visiting | {index})
                     for caller in callers.get(entries[index]['kernel'], ())
                     if caller not in visiting]
            chains[index] = entries[index]['seconds'] + max(later, default=0.0)
        return chains[index]

    return [chain(index, frozenset()) for index in range(len(entries))]


def precompile(method: str, path: Path = HINTS, on_compile=None, niceness: int = 0) -> bool:
    """
    Compile ``method``'s hinted kernels on every core when numba's cache lacks them.

    ``method``: a method, or several separated by commas, whose kernels then share the
    processes (no core waits between one method's last kernels and the next's first).

    Returns whether child processes compiled: False on a warm cache (the probes load
    from it: the cheapest hinted kernel, and the cheapest of those fewest other methods
    share), on one core, or without hints.  ``on_compile`` is called once a probe
    missed, before anything else compiles; the children run ``niceness`` lower in
    priority (where the caller plans meanwhile).  A kernel goes to a child once the hinted
    kernels its source calls are compiled, so that no child compiles them again; a
    kernel in the cache only loads there.  Children that fail or die only leave their
    kernels to the caller's warm-up.
    """
    entries = _hinted(method, path)
    probed = []
    try:
        for probe in _probes(entries) if entries else ():
            probed.append(probe)
            before = cache_misses()
            missed = _compile_entry(entries[probe])
            _PROBE_MISSES[0] += cache_misses() - before
            if missed:
                break
        else:
            return False
    except Exception as error:  # noqa: B902 - stale hints only cost the speed-up
        _LOGGER.debug('kernel hints %s not used: %r', path, error)
        return False
    if on_compile is not None:
        on_compile()
    processes = min(compile_processes(), len(entries) - 1)
    if processes < 2:
        return False
    _LOGGER.info('compiling the kernels of %s on %d processes (the numba cache lacks them: '
                 'a fresh install, an upgrade or a first use; once only)', method, processes)
    callees = _callees()
    hinted = {entry['kernel'] for entry in entries}
    # What each kernel waits for: the hinted kernels its source calls, itself left out.
    waits = [(callees.get(entry['kernel'], set()) & hinted) - {entry['kernel']}
             for entry in entries]
    chains = _chain_seconds(entries, waits)
    # The longest chain first: its last caller ends the compile.
    pending = sorted((index for index in range(len(entries)) if index not in probed),
                     key=lambda index: -chains[index])
    done = {entries[probe]['kernel'] for probe in probed}
    running = 0
    ready = threading.Condition()
    command = [sys.executable, '-m', __name__, method, str(path), str(int(niceness))]
    children = []

    def take():
        # The first pending kernel whose hinted callees are all compiled; while none is,
        # wait for a running one (an idle child would compile those callees twice), and
        # with none running, the first pending one.
        nonlocal running
        with ready:
            while pending:
                at = next((at for at, index in enumerate(pending) if waits[index] <= done),
                          None if running else 0)
                if at is not None:
                    running += 1
                    return pending.pop(at)
                ready.wait()
            return None

    def finish(index):
        nonlocal running
        with ready:
            running -= 1
            done.add(entries[index]['kernel'])
            ready.notify_all()

    def feed(child):
        # One task at a time: the child answers each index once it is in the cache.
        try:
            while True:
                index = take()
                if index is None:
                    return
                try:
                    child.stdin.write(f'{index}\n')
                    child.stdin.flush()
                    answered = bool(child.stdout.readline())
                finally:
                    finish(index)
                if not answered:
                    return
        except OSError:
            return
        finally:
            child.stdin.close()

    try:
        for _ in range(processes):
            children.append(subprocess.Popen(command, stdin=subprocess.PIPE,
                                             stdout=subprocess.PIPE,
                                             stderr=subprocess.DEVNULL, text=True))
        feeders = [threading.Thread(target=feed, args=(child,), daemon=True)
                   for child in children]
        for feeder in feeders:
            feeder.start()
        for feeder in feeders:
            feeder.join()
    except OSError as error:
        _LOGGER.debug('kernel compiling processes failed: %r', error)
    finally:
        for child in children:
            # A child whose stdin closed ends after its compile; an interrupted one is killed.
            try:
                child.wait(timeout=_CHILD_EXIT_SECONDS)
            except subprocess.TimeoutExpired:
                child.kill()
                child.wait()
            child.stdout.close()
    return True


def _serve(method: str, path: str, niceness: str = '0') -> None:
    """Child of :func:`precompile`: compile each entry index read from stdin, echo it."""
    if int(niceness) > 0 and hasattr(os, 'nice'):
        os.nice(int(niceness))
    entries = _hinted(method, Path(path))
    for line in sys.stdin:
        try:
            _compile_entry(entries[int(line)])
        except Exception:  # noqa: B902 - the parent's warm-up compiles what failed here
            pass
        sys.stdout.write(line)
        sys.stdout.flush()


if __name__ == '__main__':
    _serve(*sys.argv[1:4])
