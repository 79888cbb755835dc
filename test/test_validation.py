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


import math

import numpy as np
import pytest

from wism_planner.dtp import solve_dtp
from wism_planner.instances import random_instance
from wism_planner.solver import plan_tour
from wism_planner.validation import (check_integer, check_nonnegative_number,
                                     check_positive_number)

NOT_INTEGERS = [True, 2.0, 1.5, '3', None, math.nan]
NOT_NUMBERS = [True, '1.0', None, [1.0]]


@pytest.mark.parametrize('value', [1, 7, np.int64(3), np.uint8(200)])
def test_integers_pass_as_int(value):
    assert check_integer(value, 'k') == int(value) and type(check_integer(value, 'k')) is int


@pytest.mark.parametrize('value', NOT_INTEGERS + [0, -3, np.int32(0)])
def test_everything_else_is_refused_by_name(value):
    with pytest.raises(ValueError, match=r'^k must be a positive integer; got '):
        check_integer(value, 'k')
    assert check_integer(0, 'k', minimum=0) == 0
    with pytest.raises(ValueError, match=r'k must be an integer >= 0'):
        check_integer(-1, 'k', minimum=0)


@pytest.mark.parametrize('value', [0.5, 3, np.float32(0.25), np.int16(2)])
def test_positive_numbers_pass_as_float(value):
    assert check_positive_number(value, 'r') == pytest.approx(float(value))
    assert check_nonnegative_number(value, 'g') == pytest.approx(float(value))
    assert check_nonnegative_number(0, 'g') == 0.0


@pytest.mark.parametrize('value', NOT_NUMBERS + [0.0, -1.0, math.inf, math.nan])
def test_other_numbers_are_refused_by_name(value):
    with pytest.raises(ValueError, match=r'^r must be a positive finite number; got '):
        check_positive_number(value, 'r')


@pytest.mark.parametrize('value', NOT_NUMBERS + [-1e-9, math.inf, math.nan])
def test_negative_or_infinite_tolerances_are_refused(value):
    with pytest.raises(ValueError, match=r'^g must be a finite number >= 0; got '):
        check_nonnegative_number(value, 'g')


@pytest.mark.parametrize('call', [
    lambda points: solve_dtp(points, np.arange(5), k_max=2.0),
    lambda points: plan_tour(points, time_limit=1.0, k_max=2.0),
])
def test_solve_dtp_and_plan_tour_agree_on_k_max(call):
    """Both entry points refuse k_max = 2.0 (they used to disagree) and say so."""
    with pytest.raises(ValueError, match='k_max must be a positive integer; got 2.0'):
        call(random_instance(5, 1.0, seed=0))
