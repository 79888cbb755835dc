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
The documentation builds without a warning and holds every declared name.

The site is built once (Sphinx, warnings as errors, as CI and rosdoc2 build it); every
node parameter, topic, service and CLI flag must be in its pages, and the results page
must be what ``benchmarks/results.py`` makes of the CSVs.
"""

import html
from pathlib import Path
import re
import subprocess
import sys

import pytest

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / 'benchmarks'))

pytest.importorskip('sphinx')
pytest.importorskip('myst_parser')
pytest.importorskip('sphinxarg')

# Under pytest-xdist (--dist loadgroup) one worker runs the module: the site builds once.
pytestmark = pytest.mark.xdist_group('docs')


@pytest.fixture(scope='module')
def site(tmp_path_factory):
    out = tmp_path_factory.mktemp('html')
    result = subprocess.run([sys.executable, '-m', 'sphinx', '-W', '--keep-going', '-q', '-b',
                             'html', str(ROOT / 'doc'), str(out)], capture_output=True,
                            text=True, timeout=600)
    assert result.returncode == 0, result.stdout + result.stderr
    return out


def page_text(site, name) -> str:
    """Return a built page's text, tags left out."""
    return html.unescape(re.sub(r'<[^>]+>', ' ', (site / f'{name}.html').read_text()))


def test_the_pages_are_built(site):
    for name in ('index', 'guide', 'node', 'cli', 'api', 'model_card', 'results'):
        assert (site / f'{name}.html').is_file(), name


def test_every_node_parameter_and_endpoint_is_in_the_node_page(site):
    from wism_planner.interface import ENDPOINTS
    from wism_planner.service import PARAMETERS

    text = page_text(site, 'node')
    rows = re.findall(r'<tr[^>]*>(.*?)</tr>', (site / 'node.html').read_text(), re.S)
    first_cells = {html.unescape(re.sub(r'<[^>]+>', '', re.split(r'</t[dh]>', row)[0])).strip()
                   for row in rows}
    missing = [name for name in PARAMETERS if name not in first_cells]
    assert not missing, f'parameters missing from the node page: {missing}'
    missing = [e.name for e in ENDPOINTS if e.name not in first_cells]
    assert not missing, f'topics missing from the node page: {missing}'
    for endpoint in ENDPOINTS:
        assert endpoint.type_name in text


def test_every_cli_flag_is_in_the_cli_page(site):
    from wism_planner.cli import dtp_parser, plan_parser, train_parser

    text = page_text(site, 'cli')
    flags = set()
    for parser in (plan_parser(), dtp_parser(), train_parser()):
        stack = [parser]
        while stack:
            current = stack.pop()
            for action in current._actions:
                flags.update(option for option in action.option_strings
                             if option.startswith('--'))
                if isinstance(action.choices, dict):
                    # Subcommands (wism-train dataset / fit).
                    stack += [sub for sub in action.choices.values() if hasattr(sub, '_actions')]
    missing = sorted(flag for flag in flags if flag not in text)
    assert not missing, f'flags missing from the CLI page: {missing}'


def test_the_api_page_documents_the_entry_points(site):
    text = page_text(site, 'api')
    for name in ('plan_tour', 'Tour', 'PlanParameters', 'Problem', 'solve_dtp', 'solve_exact',
                 'StopReason', 'path_to_cdr'):
        assert name in text, name


def test_the_results_page_is_what_the_csvs_make():
    import results

    assert (ROOT / 'doc' / 'results.md').read_text(encoding='utf-8') == results.page()
