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


"""What several test modules share: rclpy (mandatory where CI says so), a domain, children."""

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


def private_domain_id() -> int:
    """Return a ROS domain id of this process's own (1..100), away from the default 0."""
    return 1 + os.getpid() % 100


def child_processes() -> list:
    """Return the pids of this process's children (Linux /proc)."""
    me = os.getpid()
    children = []
    for entry in os.listdir('/proc'):
        if entry.isdigit():
            try:
                stat = (Path('/proc') / entry / 'stat').read_text()
            except OSError:
                continue
            # The command name (in parentheses) may hold spaces; the parent pid follows it.
            if int(stat.rsplit(')', 1)[1].split()[1]) == me:
                children.append(int(entry))
    return children
