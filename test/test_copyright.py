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
The license header of every Python file, as ``ros2 pkg create`` checks it in colcon test.

ament_copyright comes with ROS (not PyPI); without it the same header is checked here
line by line against setup.py's license (Apache-2.0).
"""

import importlib.util
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PATHS = ['wism_planner', 'msg_adapters', 'test', 'benchmarks', 'launch']
APACHE = [
    '# Licensed under the Apache License, Version 2.0 (the "License");',
    '# you may not use this file except in compliance with the License.',
    '# You may obtain a copy of the License at',
    '#     http://www.apache.org/licenses/LICENSE-2.0',
    '# Unless required by applicable law or agreed to in writing, software',
    '# distributed under the License is distributed on an "AS IS" BASIS,',
    '# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.',
    '# See the License for the specific language governing permissions and',
    '# limitations under the License.',
]


def python_files():
    files = [ROOT / 'setup.py']
    for folder in PATHS:
        files += sorted((ROOT / folder).rglob('*.py'))
    return files


@pytest.mark.copyright
@pytest.mark.linter
def test_copyright():
    if importlib.util.find_spec('ament_copyright') is not None:
        from ament_copyright.main import main

        assert main(argv=[str(ROOT / p) for p in PATHS]) == 0, 'Found errors'
        return
    missing = []
    for path in python_files():
        text = path.read_text(encoding='utf-8')
        head = [line.rstrip() for line in text.splitlines()[:14] if line.strip() != '#']
        if not head or not head[0].startswith('# Copyright ') or \
                [line for line in head if line in APACHE] != APACHE:
            missing.append(str(path.relative_to(ROOT)))
    assert not missing, f'no Apache-2.0 header in: {", ".join(missing)}'
