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
Independent tasks on local worker processes or on a Ray cluster (optional extra).

Work that outgrows one machine (labelling training windows, the paper's benchmark
sweeps) is a list of independent calls.  :func:`run_tasks` runs them on a local
process pool or, given a Ray address, as Ray tasks of one CPU each, and yields each
outcome as it finishes, so the caller keeps (and writes) finished work when others
fail.  Ray is imported only here and only when an address is given; planning never
imports this module.
"""

from concurrent.futures import as_completed, ProcessPoolExecutor
import logging
import multiprocessing
import os
import re

#: Ray addresses: start a local instance, join the cluster this machine belongs to, or
#: a Ray Client address.
RAY_ADDRESS_FORMS = ('local', 'auto', 'ray://HOST:PORT')
_CLIENT_ADDRESS = re.compile(r'ray://[^\s:/]+:\d+')


def check_ray_address(address) -> str:
    """Return ``address`` if it is one of :data:`RAY_ADDRESS_FORMS`; else ValueError."""
    if not isinstance(address, str) or not (address in ('local', 'auto') or
                                            _CLIENT_ADDRESS.fullmatch(address)):
        raise ValueError(f"ray address must be 'local', 'auto' or 'ray://host:port'; "
                         f'got {address!r}')
    return address


def import_ray():
    """Return the ``ray`` module, or raise ImportError saying how to install it."""
    try:
        import ray
    except ImportError as error:
        raise ImportError("Ray is not installed: pip install -e '.[ray]' (or "
                          "pip install 'ray[client]==2.60.*')") from error
    return ray


def run_tasks(function, arguments, *, ray_address: str | None = None,
              workers: int | None = None, max_retries: int = 2):
    """
    Call ``function(*args)`` for every tuple in ``arguments``; yield (position, outcome).

    Outcomes come in the order the tasks finish: the return value, or the exception
    that ended the task.  Locally ``workers`` spawned processes run the tasks once
    each.  With ``ray_address`` (see :func:`check_ray_address`) each task takes one
    CPU of the cluster and a task that raises or loses its worker is run again up to
    ``max_retries`` times; ``workers`` then caps the CPUs of a ``'local'`` instance.
    ``function`` must be importable by the workers (defined in an installed module or
    in the calling script).
    """
    arguments = list(arguments)
    if not arguments:
        return
    if ray_address is None:
        yield from _run_local(function, arguments, workers)
    else:
        yield from _run_ray(function, arguments, check_ray_address(ray_address), workers,
                            max_retries)


def _run_local(function, arguments, workers):
    context = multiprocessing.get_context('spawn')
    pool = ProcessPoolExecutor(max_workers=workers or os.cpu_count() or 1, mp_context=context)
    try:
        futures = {pool.submit(function, *args): k for k, args in enumerate(arguments)}
        for future in as_completed(futures):
            error = future.exception()
            yield futures[future], future.result() if error is None else error
    finally:
        # A caller that stops early (an interrupt) drops the tasks not yet started.
        pool.shutdown(wait=True, cancel_futures=True)


def _call(function, *args):
    # A plain function for Ray to wrap, whatever callable ``function`` is.
    return function(*args)


def _run_ray(function, arguments, address, workers, max_retries):
    ray = import_ray()
    started = not ray.is_initialized()
    if started:
        options = {'log_to_driver': False, 'logging_level': logging.WARNING}
        if address == 'local':
            ray.init(address='local', num_cpus=workers, include_dashboard=False, **options)
        else:
            ray.init(address=address, **options)
    try:
        remote = ray.remote(num_cpus=1, max_retries=max_retries,
                            retry_exceptions=True)(_call)
        pending = {remote.remote(function, *args): k for k, args in enumerate(arguments)}
        while pending:
            done, _ = ray.wait(list(pending), num_returns=1)
            for ref in done:
                position = pending.pop(ref)
                try:
                    outcome = ray.get(ref)
                except ray.exceptions.RayTaskError as error:
                    # The task's own exception, raised on its last try.
                    outcome = error.cause if error.cause is not None else error
                except ray.exceptions.RayError as error:
                    outcome = error
                yield position, outcome
    finally:
        if started:
            ray.shutdown()
