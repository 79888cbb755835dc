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
from wism_planner.service import check_parameters, PARAMETERS
from wism_planner.solver import method_options, METHODS, plan_tour, PlanParameters
from wism_planner.validation import (check_integer, check_nonnegative_number,
                                     check_positive_number, Choice, Flag, Interval, Text)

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


def _refused_by(constraint):
    """Values outside ``constraint``, derived here from its declared type and bounds."""
    values = ['1', [1], object()]
    if isinstance(constraint, Interval):
        values.append(True)
        if constraint.kind is int:
            values += [1.5, 2.0]
            step = 1
        else:
            values += [math.nan, math.inf, -math.inf]
            step = 1e-9 * max(1.0, abs(constraint.high or 0.0), abs(constraint.low or 0.0))
        if constraint.low is not None:
            values.append(constraint.low if constraint.open_low else constraint.low - step)
        if constraint.high is not None:
            values.append(constraint.high + step)
        if not constraint.optional:
            values.append(None)
    elif isinstance(constraint, Choice):
        values += [None, 1, '', constraint.options[0].upper() + '?']
    elif isinstance(constraint, Flag):
        values += [None, 1, 0, 'yes']
    return values


def _accepted_by(constraint):
    """Values inside ``constraint``: its ends, a numpy scalar, None where optional."""
    if isinstance(constraint, Interval):
        kind = constraint.kind
        low = constraint.low if constraint.low is not None else -1e6
        if constraint.open_low:
            low = low + (1 if kind is int else 1e-9)
        high = constraint.high if constraint.high is not None else low + 1000
        values = [kind(low), kind(high), (np.int64 if kind is int else np.float32)(high)]
        return values + [None] * constraint.optional
    if isinstance(constraint, Choice):
        return list(constraint.options)
    return [True, False, np.bool_(True)]


DECLARED = [(name, declared.metadata['constraint'])
            for name, declared in PlanParameters.declared().items()
            if declared.metadata['constraint'] is not None]
# Options whose range depends on population_size: checked with the largest population.
ROOM = {'tournament_size': {'population_size': 100000}, 'elite_size': {'population_size': 100000},
        'population_size': {'tournament_size': 1, 'elite_size': 0}}


def test_every_option_is_declared_with_a_description_and_a_constraint():
    declared = PlanParameters.declared()
    assert len(declared) == len(set(declared)) >= 13
    for name, field in declared.items():
        assert field.metadata['description'], name
        assert name == 'model' or field.metadata['constraint'] is not None, name


@pytest.mark.parametrize('name, constraint', DECLARED, ids=[name for name, _ in DECLARED])
def test_options_refuse_what_their_constraint_excludes_by_name(name, constraint):
    """Generated from the declarations: each excluded value is refused, naming the option."""
    for value in _refused_by(constraint):
        with pytest.raises(ValueError, match=f'^{name} must be '):
            PlanParameters().replace(**ROOM.get(name, {}), **{name: value})


@pytest.mark.parametrize('name, constraint', DECLARED, ids=[name for name, _ in DECLARED])
def test_options_accept_what_their_constraint_includes_as_python_values(name, constraint):
    for value in _accepted_by(constraint):
        got = PlanParameters().replace(**ROOM.get(name, {}), **{name: value}).options()[name]
        if value is None:
            assert got is None
        else:
            plain = value.item() if hasattr(value, 'item') else value
            # numpy scalars come back as the Python type.
            assert got == pytest.approx(value) and isinstance(got, type(plain)) and \
                not isinstance(got, np.generic), (name, value)


@pytest.mark.parametrize('name', [name for name, spec in PARAMETERS.items()
                                  if name not in PlanParameters.declared()])
def test_node_only_parameters_refuse_what_their_constraint_excludes(name):
    constraint = PARAMETERS[name].constraint
    for value in _refused_by(constraint):
        if isinstance(constraint, Text) and isinstance(value, str):
            continue
        with pytest.raises(ValueError, match=f'^{name} must be '):
            check_parameters({name: value})
    for value in _accepted_by(constraint) if not isinstance(constraint, Text) else ['', 'x']:
        if value is not None:
            check_parameters({name: value.item() if hasattr(value, 'item') else value})


@pytest.mark.parametrize('name, constraint', DECLARED, ids=[name for name, _ in DECLARED])
def test_plan_tour_and_the_node_refuse_with_the_same_message(name, constraint):
    """The keyword, the parameter object and the node's parameter agree on every option."""
    bad = _refused_by(constraint)[-1]
    method = next(m for m in METHODS if name in method_options(m))
    points = random_instance(6, 1.0, seed=0)
    with pytest.raises(ValueError) as keyword:
        plan_tour(points, time_limit=1.0, method=method, **ROOM.get(name, {}), **{name: bad})
    with pytest.raises(ValueError) as declared:
        PlanParameters().replace(**ROOM.get(name, {}), **{name: bad})
    assert str(keyword.value) == str(declared.value)
    if name in PARAMETERS:
        with pytest.raises(ValueError) as node:
            check_parameters({**ROOM.get(name, {}), name: bad})
        assert str(node.value) == str(declared.value)


def test_cross_constraints_name_both_options():
    for options in ({'population_size': 10, 'elite_size': 10},
                    {'population_size': 10, 'tournament_size': 11}):
        with pytest.raises(ValueError, match='population_size = 10'):
            PlanParameters().replace(**options)


def test_options_of_other_methods_are_refused_as_keywords_not_in_the_object():
    points = random_instance(6, 1.0, seed=0)
    with pytest.raises(ValueError, match="unknown option.*'sa'.*valid: samples, stall_time$"):
        plan_tour(points, time_limit=1.0, method='sa', population_size=50)
    # The object holds every option; a method reads its own (here: the final IRIS's).
    parameters = PlanParameters().replace(population_size=50, k_max=8)
    tour = plan_tour(points, time_limit=1.0, method='baseline', parameters=parameters)
    assert tour.parameters == {'k_max': 8, 'gap_tolerance': 1e-3, 'stall_time': 0.0}


def test_solve_dtp_and_plan_tour_agree_on_k_max():
    """Both entry points refuse k_max = 2.0 (they used to disagree) with one message."""
    points = random_instance(5, 1.0, seed=0)
    messages = []
    for call in (lambda: solve_dtp(points, np.arange(5), k_max=2.0),
                 lambda: plan_tour(points, time_limit=1.0, k_max=2.0),
                 lambda: check_parameters({'k_max': 2.0})):
        with pytest.raises(ValueError, match=r'^k_max must be an integer .*; got 2\.0$') as error:
            call()
        messages.append(str(error.value))
    assert len(set(messages)) == 1


def test_solve_dtp_refuses_an_infinite_time_limit_like_plan_tour():
    points = random_instance(5, 1.0, seed=0)
    for call in (lambda: solve_dtp(points, np.arange(5), time_limit=math.inf),
                 lambda: plan_tour(points, time_limit=math.inf)):
        with pytest.raises(ValueError, match='time_limit must be a positive'):
            call()
