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
the plans still cost about 1.2 s of the 1.8 s.  A warm-up that loaded everything from
the cache writes down the signatures that were called from Python; the next process
loads exactly those (``Dispatcher.compile`` reads numba's cache first) and skips the
plans.  A record is keyed by the package's sources and by numba's and Python's
versions: after any change the plans run again and write a new one.

The records go to ``WISM_PLANNER_CACHE_DIR``, else ``NUMBA_CACHE_DIR``, else
``~/.cache/wism_planner`` (``$XDG_CACHE_HOME``).  A directory that cannot be written
only costs the saving.
"""

import hashlib
import importlib
import logging
import os
from pathlib import Path
import pickle
import sys
import tempfile

import numba
from numba.core.registry import CPUDispatcher

_LOGGER = logging.getLogger('wism_planner')
_PACKAGE = __name__.rpartition('.')[0]


def record_dir() -> Path:
    """Return the directory of the warm-up records."""
    for variable in ('WISM_PLANNER_CACHE_DIR', 'NUMBA_CACHE_DIR'):
        if os.environ.get(variable):
            return Path(os.environ[variable])
    base = os.environ.get('XDG_CACHE_HOME') or Path.home() / '.cache'
    return Path(base) / 'wism_planner'


def _dispatchers() -> dict:
    """Return this package's loaded kernels by 'module:name'."""
    found = {}
    for module_name, module in list(sys.modules.items()):
        if module is None or not module_name.startswith(_PACKAGE + '.'):
            continue
        for name, value in list(vars(module).items()):
            if isinstance(value, CPUDispatcher) and value.py_func.__module__ == module_name:
                found[f'{module_name}:{name}'] = value
    return found


def cache_misses() -> int:
    """Return how many kernel signatures this process has compiled (not loaded) so far."""
    return sum(sum(kernel.stats.cache_misses.values()) for kernel in _dispatchers().values())


def _key(method: str, with_model: bool) -> str:
    digest = hashlib.sha256()
    for part in (method, str(with_model), numba.__version__, sys.version, sys.platform):
        digest.update(part.encode() + b'\0')
    for source in sorted(Path(__file__).parent.glob('*.py')):
        digest.update(source.name.encode() + b'\0' + source.read_bytes())
    return digest.hexdigest()


def _path(method: str, with_model: bool) -> Path:
    model = '-model' if with_model else ''
    return record_dir() / f'warm-up-{method}{model}-py{sys.version_info[0]}{sys.version_info[1]}'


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
