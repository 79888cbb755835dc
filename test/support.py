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


"""What test modules share: rclpy and Ray (mandatory where CI says so), a domain, children."""

import importlib
import os
from pathlib import Path

import pytest


def import_rclpy():
    """
    Return the rclpy module.

    Without it the calling test module is skipped, unless ``WISM_REQUIRE_ROS`` is set
    to anything but 0 (CI sets it): then the import error fails the run.
    """
    if os.environ.get('WISM_REQUIRE_ROS', '0') not in ('', '0'):
        return importlib.import_module('rclpy')
    return pytest.importorskip('rclpy', reason='rclpy is not installed: pip install -e .[ros]')


def import_ray():
    """
    Return the ray module, as :func:`import_rclpy` does rclpy.

    ``WISM_REQUIRE_RAY`` (set by CI) turns the skip without it into a failure.
    """
    if os.environ.get('WISM_REQUIRE_RAY', '0') not in ('', '0'):
        return importlib.import_module('ray')
    return pytest.importorskip('ray', reason="Ray is not installed: pip install -e '.[ray]'")


def private_domain_id() -> int:
    """Return a ROS domain id of this process's own (1..100), away from the default 0."""
    return 1 + os.getpid() % 100


def child_processes() -> list:
    """
    Return the pids of this process's children (Linux /proc).

    Leaves out multiprocessing's resource tracker: the first spawned pool of a process
    (a labelling or benchmark test) starts it, and it lives as long as the process.
    """
    me = os.getpid()
    children = []
    for entry in os.listdir('/proc'):
        if entry.isdigit():
            try:
                stat = (Path('/proc') / entry / 'stat').read_text()
                command = (Path('/proc') / entry / 'cmdline').read_bytes()
            except OSError:
                continue
            # The command name (in parentheses) may hold spaces; the parent pid follows it.
            if int(stat.rsplit(')', 1)[1].split()[1]) == me and \
                    b'multiprocessing.resource_tracker' not in command:
                children.append(int(entry))
    return children
