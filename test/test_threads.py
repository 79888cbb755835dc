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


"""Tests of the thread team that shares batches of independent work."""

import threading

import pytest

from wism_planner.threads import ThreadTeam


@pytest.mark.parametrize('threads, count', [(1, 7), (2, 7), (3, 2), (2, 1), (2, 0)])
def test_slices_cover_the_range_once(threads, count):
    """Every index is worked on exactly once, in at most ``threads`` slices."""
    seen = []
    names = set()
    lock = threading.Lock()

    def work(start, stop):
        with lock:
            seen.extend(range(start, stop))
            names.add(threading.current_thread().name)

    with ThreadTeam(threads) as team:
        team.run(work, count)
        team.run(work, count)
    assert sorted(seen) == sorted(list(range(count)) * 2)
    assert len(names) <= min(threads, max(count, 1))


def test_a_slice_runs_on_another_thread_and_its_error_is_raised():
    """With two threads the second slice runs on a pool thread; its exception reaches run."""
    main = threading.current_thread().name
    where = {}

    def work(start, stop):
        where[start] = threading.current_thread().name
        if start > 0:
            raise RuntimeError('slice failed')

    team = ThreadTeam(2)
    with pytest.raises(RuntimeError, match='slice failed'):
        team.run(work, 4)
    team.close()
    assert where[0] == main and where[2] != main
    with pytest.raises(ValueError, match='threads'):
        ThreadTeam(0)
