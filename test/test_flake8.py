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

"""flake8 with ament's configuration, as ``ros2 pkg create`` sets it up for colcon test."""

from pathlib import Path
import subprocess
import sys

import flake8
import pytest

ROOT = Path(__file__).resolve().parents[1]
# The package's Python; not the virtual environments and build trees around it.
PATHS = ['wism_planner', 'msg_adapters', 'test', 'benchmarks', 'launch', 'setup.py']


@pytest.mark.flake8
@pytest.mark.linter
def test_flake8():
    if sys.version_info >= (3, 12) and int(flake8.__version__.split('.')[0]) < 5:
        # PyPI's ament-lint-flake8 0.14.4 pins flake8 4.0.1, which reads entry points
        # with an API Python 3.12 removed; Jazzy's own ament_flake8 and Python 3.11 run it.
        pytest.skip(f'flake8 {flake8.__version__} does not run on Python 3.12')
    # In a fresh interpreter: flake8 forks worker processes, and a fork of this process
    # (threads left by earlier tests: numba, Ray, rclpy) can deadlock.
    result = subprocess.run([sys.executable, '-m', 'ament_flake8.main', *PATHS], cwd=ROOT,
                            capture_output=True, text=True, timeout=600)
    assert result.returncode == 0, 'Found code style errors / warnings:\n' + result.stdout
