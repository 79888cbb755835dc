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


import csv
import math
from pathlib import Path
import subprocess
import sys

import pytest

from support import import_ray
from wism_planner.cluster import check_ray_address, run_tasks

PAPER = Path(__file__).resolve().parents[1] / 'benchmarks' / 'paper.py'


@pytest.mark.parametrize('address', ['local', 'auto', 'ray://head.example:10001',
                                     'ray://10.0.0.2:10001'])
def test_ray_addresses_in_the_documented_forms_are_accepted(address):
    assert check_ray_address(address) == address


@pytest.mark.parametrize('address', ['', 'LOCAL', 'ray://head', 'http://head:10001',
                                     'ray://head:port', 10001, None])
def test_other_ray_addresses_are_rejected_with_the_forms(address):
    with pytest.raises(ValueError, match="'local', 'auto' or 'ray://host:port'"):
        check_ray_address(address)


def test_local_tasks_yield_every_outcome_failures_included():
    """Each position once, with its value; a failing call yields its exception."""
    outcomes = dict(run_tasks(math.sqrt, [(4.0,), (-1.0,), (2.25,)], workers=2))
    assert sorted(outcomes) == [0, 1, 2]
    assert outcomes[0] == 2.0 and outcomes[2] == 1.5
    assert isinstance(outcomes[1], ValueError)
    assert list(run_tasks(math.sqrt, [])) == []


@pytest.mark.ray
def test_ray_tasks_yield_every_outcome_failures_included(ray_instance):
    """The same outcomes as the local pool, on a real local Ray instance."""
    outcomes = dict(run_tasks(math.sqrt, [(4.0,), (-1.0,), (2.25,)], ray_address='local',
                              workers=2, max_retries=1))
    assert sorted(outcomes) == [0, 1, 2]
    assert outcomes[0] == 2.0 and outcomes[2] == 1.5
    assert isinstance(outcomes[1], ValueError)


def paper_rows(folder, *extra):
    subprocess.run([sys.executable, str(PAPER), '--n', '12', '--density', '1',
                    '--instances', '2', '--runs', '2', '--time-limits', '0.2',
                    '--methods', 'awism-ea', 'aa', '--rates-seconds', '0', '--out',
                    str(folder), *extra], check=True, capture_output=True, timeout=300)
    with open(folder / 'runs.csv', newline='', encoding='utf-8') as stream:
        return list(csv.DictReader(stream))


@pytest.mark.ray
def test_paper_benchmark_on_ray_gathers_the_same_runs(tmp_path):
    """Every run comes back into the CSV; deterministic methods give the same costs."""
    import_ray()
    local = paper_rows(tmp_path / 'local', '--workers', '2')
    spread = paper_rows(tmp_path / 'ray', '--ray', 'local', '--workers', '2')
    key = ('n', 'density', 'instance', 'run', 'method', 'time_limit')
    assert [[r[k] for k in key] for r in spread] == [[r[k] for k in key] for r in local]
    # 2 instances: a baseline and an 'aa' run each, 2 x 2 awism-ea runs.
    assert len(spread) == 8
    for a, b in zip(local, spread):
        if a['method'] in ('baseline', 'aa'):
            assert float(a['cost']) == pytest.approx(float(b['cost']), rel=1e-9)
    assert all(float(r['c_r']) == 1.0 for r in spread if r['method'] == 'baseline')


def test_paper_benchmark_rejects_a_bad_ray_address(tmp_path):
    result = subprocess.run([sys.executable, str(PAPER), '--ray', 'head:6379', '--out',
                             str(tmp_path)], capture_output=True, text=True, timeout=120)
    assert result.returncode == 2 and 'ray://host:port' in result.stderr
