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

"""After warm_up, no request of any shape compiles a kernel: numba's own record says so."""

import json
import os
import subprocess
import sys

import pytest

from wism_planner.solver import METHODS

# Runs in a fresh process: warm_up alone, then a battery of requests; prints the kernels
# whose compiled signatures changed in between (numba's dispatchers keep the record).
_BATTERY = r"""
import importlib, json, pkgutil, sys
import numba, numpy as np
import wism_planner
from wism_planner import plan_tour
from wism_planner.problem import tolerance_intervals
from wism_planner.solver import warm_up

def signatures():
    out = {}
    for info in pkgutil.iter_modules(wism_planner.__path__):
        module = importlib.import_module('wism_planner.' + info.name)
        for name, value in vars(module).items():
            if isinstance(value, numba.core.registry.CPUDispatcher):
                out[info.name + '.' + name] = len(value.signatures)
    return out

method = sys.argv[1]
warm_up(method)
before = signatures()
rng = np.random.default_rng(11)
for n in (1, 2, 3, 5, 8, 9, 40):
    points = rng.uniform(0.0, 2.0 * n ** 0.5, (n, 2))
    headings = rng.uniform(0.0, 6.0, n)
    for keywords in ({}, {'start': (0.5, 0.5, 1.0)}, {'end': 'open'},
                     {'start': (0.0, 0.0, 1.0), 'end': (2.0, 2.0, 2.0)},
                     {'heading_intervals': tolerance_intervals(headings, 0.3)},
                     {'heading_intervals': tolerance_intervals(headings, 0.0)}):
        tour = plan_tour(points, time_limit=0.05, method=method, **keywords)
        tour.sample(0.2)
    plan_tour(np.vstack([points, points[:2]]), time_limit=0.05, method=method)
    if method == 'awism-ea' and n > 1:
        plan_tour(points[1:], time_limit=0.05, initial=tour)
after = signatures()
print(json.dumps({k: [before.get(k), v] for k, v in after.items() if before.get(k) != v}))
"""


@pytest.mark.parametrize('method', METHODS)
def test_no_request_compiles_after_the_warm_up(method):
    result = subprocess.run([sys.executable, '-c', _BATTERY, method], capture_output=True,
                            text=True, timeout=600, env=dict(os.environ))
    assert result.returncode == 0, result.stderr
    assert json.loads(result.stdout.strip().splitlines()[-1]) == {}
