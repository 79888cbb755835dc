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

"""The README's commands do what it says: run as written, or checked against the interface."""

import importlib
from pathlib import Path
import re
import shlex
import subprocess
import sys

import pytest
from support import import_rclpy
import yaml

ROOT = Path(__file__).resolve().parent.parent
README = (ROOT / 'README.md').read_text(encoding='utf-8')


def blocks(language=''):
    """Return the README's fenced blocks of ``language`` ('' for plain ones)."""
    found, current = [], None
    for line in README.splitlines():
        fence = line.strip()
        if current is None and fence.startswith('```'):
            current = (fence[3:], [])
        elif current is not None and fence == '```':
            if current[0] == language:
                found.append('\n'.join(current[1]) + '\n')
            current = None
        elif current is not None:
            current[1].append(line)
    return found


def test_the_readme_is_short():
    assert len(README.splitlines()) <= 180


def test_ci_runs_the_test_command_as_written():
    (command,) = [b.strip() for b in blocks() if 'pytest' in b]
    assert command in (ROOT / '.ci' / 'run').read_text(encoding='utf-8')


def test_the_main_job_plans_prints_and_draws(tmp_path):
    (command,) = [b.strip() for b in blocks() if 'wism-plan' in b and 'pip install' in b]
    plan = shlex.split(command.split('&& ')[-1])
    assert plan[0] == '.venv/bin/wism-plan'
    result = subprocess.run([sys.executable, '-m', 'wism_planner.cli', 'plan', *plan[1:]],
                            cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stderr
    assert 'cost' in result.stdout and 'lower bound' in result.stdout
    assert (tmp_path / 'tour.png').stat().st_size > 10000


def test_the_library_example_runs():
    (code,) = blocks('python')
    namespace = {}
    exec(compile(code, 'README.md', 'exec'), namespace)
    tour = namespace['tour']
    assert sorted(tour.sequence.tolist()) == list(range(40))
    assert tour.cost >= tour.lower_bound > 0.0


def _fill(message, values):
    """Set ``values`` (a dict from YAML) on ``message``, as `ros2 topic pub` does."""
    types = message.get_fields_and_field_types()
    for name, value in values.items():
        assert name in types, f'{type(message).__name__} has no field {name}'
        if isinstance(value, dict):
            _fill(getattr(message, name), value)
        elif isinstance(value, list):
            package, type_name = re.match(r'sequence<(\w+)/(\w+)>', types[name]).groups()
            kind = getattr(importlib.import_module(f'{package}.msg'), type_name)
            items = []
            for item in value:
                element = kind()
                _fill(element, item)
                items.append(element)
            setattr(message, name, items)
        else:
            setattr(message, name, type(getattr(message, name))(value))


def test_the_ros2_commands_name_the_nodes_interface():
    import_rclpy()
    from wism_planner.interface import ENDPOINTS
    from wism_planner.node import interface_type
    from wism_planner.service import coerce_parameter

    (commands,) = [b for b in blocks() if 'ros2 ' in b]
    endpoints = {'/' + e.name: e for e in ENDPOINTS}
    launch_files = {path.name for path in (ROOT / 'launch').iterdir()}
    for line in commands.splitlines():
        words = shlex.split(line)
        if words[:2] == ['ros2', 'topic'] and words[2] == 'pub':
            name, type_name, payload = words[-3:]
            assert endpoints[name].role == 'sub' and endpoints[name].type_name == type_name, line
            _fill(interface_type(type_name)(), yaml.safe_load(payload))
        elif words[:2] == ['ros2', 'topic']:
            assert endpoints[words[-1]].role == 'pub', line
        elif words[:2] == ['ros2', 'param']:
            assert words[2:4] == ['set', '/wism_planner'], line
            coerce_parameter(words[4], yaml.safe_load(words[5]))
        elif words[:2] == ['ros2', 'launch']:
            assert words[2] == 'wism_planner' and words[3] in launch_files, line
        elif words[0] != 'colcon':
            pytest.fail(f'a command the test does not know: {line}')
