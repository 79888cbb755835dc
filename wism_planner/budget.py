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
One plan's time budget and cancellation, shared by all of its phases.

:class:`Deadline` is made once from ``time_limit`` and ``should_stop``; every phase
(construction, headings, search, LKH, final IRIS) polls it instead of reading the
clock itself, and phases that must leave time to later ones work on a
:meth:`Deadline.share` of what remains.
"""

from enum import Enum
import math
import time


class Deadline:
    """
    A wall-clock deadline (``time.perf_counter`` seconds) and a cancel check.

    :param time_limit: seconds from ``start``; None means no clock limit.
    :param should_stop: polled by :meth:`cancelled`; once it returns True the
        deadline stays cancelled.
    :param start: the ``perf_counter`` time the budget counts from (default: now).
    """

    def __init__(self, time_limit: float | None = None, should_stop=None,
                 start: float | None = None, *, _parent: 'Deadline | None' = None):
        self.start = time.perf_counter() if start is None else float(start)
        self.end = math.inf if time_limit is None else self.start + float(time_limit)
        self._should_stop = should_stop
        self._parent = _parent
        self._cancelled = False

    def remaining(self) -> float:
        """Return the seconds left (inf without a clock limit, 0 once passed)."""
        return max(0.0, self.end - time.perf_counter())

    def elapsed(self) -> float:
        """Return the seconds since ``start``."""
        return time.perf_counter() - self.start

    def cancelled(self) -> bool:
        """Return True once ``should_stop`` returned True (here or in a parent)."""
        if not self._cancelled:
            if self._parent is not None:
                self._cancelled = self._parent.cancelled()
            elif self._should_stop is not None:
                self._cancelled = bool(self._should_stop())
        return self._cancelled

    def expired(self) -> bool:
        """Return True when the clock ran out or the run was cancelled."""
        return time.perf_counter() >= self.end or self.cancelled()

    def share(self, fraction: float, reserve: float = 0.0) -> 'Deadline':
        """
        Return a deadline ending after ``fraction`` of what remains, less ``reserve`` s.

        It shares this deadline's cancellation and never ends after it.
        """
        now = time.perf_counter()
        left = max(0.0, self.end - now - reserve)
        child = Deadline(None, start=now, _parent=self)
        child.end = min(self.end, now + fraction * left) if math.isfinite(left) else self.end
        return child

    def until(self, end: float) -> 'Deadline':
        """Return a deadline ending at ``end`` (perf_counter s) or this one's end if earlier."""
        child = Deadline(None, _parent=self)
        child.end = min(self.end, float(end))
        return child


class StopReason(str, Enum):
    """
    Why a search or an IRIS run ended (a ``str``: compares equal to its value).

    ``EXACT``: one target, nothing to search.  ``OPTIMAL``: every sequence was bounded
    and the result is within ``gap_tolerance`` of all of them (small sets).  ``DONE``:
    the method finished its own work (``'aa'``, ``'sa'``).  ``GAP``, ``K_MAX``: IRIS
    reached ``gap_tolerance`` or ``k_max``.  ``GENERATIONS``, ``EVALUATIONS``: the EA's
    caps.  ``STALLED``: ``stall_time`` seconds passed without a shorter tour.
    ``TIME_LIMIT``: the budget ran out.  ``CANCELLED``: ``should_stop`` turned True.
    """

    EXACT = 'exact'
    OPTIMAL = 'optimal'
    DONE = 'done'
    GAP = 'gap'
    K_MAX = 'k_max'
    GENERATIONS = 'generations'
    EVALUATIONS = 'evaluations'
    STALLED = 'stalled'
    TIME_LIMIT = 'time_limit'
    CANCELLED = 'cancelled'

    def __str__(self) -> str:
        return self.value
