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
Splitting a batch of independent work over threads.

The planner's kernels are numba functions compiled with ``nogil=True``: a Python
thread that calls one leaves the interpreter free, so two threads take two cores.
"""

from concurrent.futures import ThreadPoolExecutor
import os

from .validation import check_integer


def usable_cores() -> int:
    """Return how many cores this process may use (its CPU affinity where there is one)."""
    if hasattr(os, 'sched_getaffinity'):
        return len(os.sched_getaffinity(0))
    return os.cpu_count() or 1


class ThreadTeam:
    """
    Runs ``work(start, stop)`` over contiguous slices of ``range(count)`` on threads.

    The calling thread takes the first slice and ``threads - 1`` pool threads the
    rest; the pool starts on the first batch that is split and ends on :meth:`close`
    (or at the end of a ``with`` block).

    :param threads: threads per batch, >= 1 (1: the calling thread alone).
    :raises ValueError: unless ``threads`` is a positive integer.
    """

    def __init__(self, threads: int = 1):
        self.threads = check_integer(threads, 'threads')
        self._pool = None

    def run(self, work, count: int) -> None:
        """Call ``work`` on slices covering ``range(count)``; re-raise a thread's error."""
        parts = min(self.threads, count)
        if parts <= 1:
            if count > 0:
                work(0, count)
            return
        if self._pool is None:
            self._pool = ThreadPoolExecutor(self.threads - 1, thread_name_prefix='wism_work')
        bounds = [count * t // parts for t in range(parts + 1)]
        futures = [self._pool.submit(work, bounds[t], bounds[t + 1]) for t in range(1, parts)]
        try:
            work(bounds[0], bounds[1])
        finally:
            for future in futures:
                future.result()

    def close(self) -> None:
        """Stop the pool threads (after the batch they are on)."""
        if self._pool is not None:
            self._pool.shutdown(wait=True)
            self._pool = None

    def __enter__(self) -> 'ThreadTeam':
        return self

    def __exit__(self, *exc) -> None:
        self.close()
