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
The planner's methods and options: the method tables, the option groups, their checks.

:class:`PlanParameters` declares every option of :func:`~wism_planner.solver.plan_tour`
once, with its default and valid range; the ROS node's parameters, the YAML file and
the CLI's flags are derived from it.  :func:`method_options` says which options a
method reads.
"""

from dataclasses import dataclass, field, fields, replace
import os

from .dtp import IrisParameters
from .ea import EAParameters
from .surrogate import SurrogateModel
from .validation import check_options, Flag, Interval, option

METHODS = ('awism-ea', 'wism-ea', 'iwism-ea', 'mwism-ea', 'wiris-ea', 'iris-ea', 'baseline',
           'aa', 'sa')
DEFAULT_METHOD = 'awism-ea'
EA_METHODS = ('awism-ea', 'wism-ea', 'iwism-ea', 'mwism-ea', 'wiris-ea', 'iris-ea')
SURROGATE_METHODS = ('awism-ea', 'wism-ea', 'iwism-ea', 'mwism-ea')
PHASES = ('construct', 'lkh', 'search', 'memetic', 'final')
# The phases each method reports through on_progress, in order ('lkh' only when LKH's
# tour arrives in time; 'aa' and 'sa' report none).
METHOD_PHASES = {
    'awism-ea': PHASES,
    **dict.fromkeys(('iwism-ea', 'mwism-ea'), ('construct', 'lkh', 'search', 'final')),
    **dict.fromkeys(('wism-ea', 'wiris-ea', 'iris-ea'), ('construct', 'search', 'final')),
    'baseline': ('construct', 'lkh', 'final'), 'aa': (), 'sa': (),
}
#: The budget of the CLI and the node when none is given (s).
DEFAULT_TIME_LIMIT = 5.0


@dataclass(frozen=True)
class FitnessParameters:
    """The EA's fitness: the surrogate and its window cache, or the exact fitnesses' IRIS."""

    model: object = option(None, 'Surrogate model: a SurrogateModel, an .npz path or None '
                           '(the shipped model)', node=False)
    cache_size: int = option(1 << 20, 'Window costs the surrogate caches',
                             Interval(int, 1, 1 << 26))
    fitness_k_max: int = option(16, 'IRIS k_max of the exact fitnesses (wiris-ea, iris-ea)',
                                Interval(int, 1, 1 << 20))
    fitness_threads: int = option(
        2, 'Threads that share the exact fitnesses of a generation (wiris-ea, iris-ea)',
        Interval(int, 1, 64))

    def __post_init__(self):
        check_options(self)
        if not (self.model is None or isinstance(self.model, (str, os.PathLike,
                                                              SurrogateModel))):
            raise ValueError(f'model must be a SurrogateModel, a path or None; got '
                             f'{self.model!r}')


@dataclass(frozen=True)
class SearchLimits:
    """Caps on the search besides the time budget, and the paper's timing."""

    max_generations: int | None = option(
        None, 'Stop the EA after this many generations (None: no cap)',
        Interval(int, 1, optional=True), node=False)
    max_evaluations: int | None = option(
        None, 'Stop the EA once this many offspring were evaluated (None: no cap)',
        Interval(int, 1, optional=True), node=False)
    paper_timing: bool = option(
        False, "The paper's timing: the EA takes the whole time_limit and the final IRIS "
        'runs after it, unbounded', Flag(), node=False)

    def __post_init__(self):
        check_options(self)


@dataclass(frozen=True)
class MemeticParameters:
    """awism-ea's local search on true Dubins lengths after the surrogate EA."""

    # n = 100, 10 s, d = 0.1 / 1 / 10: C_r 0.942 / 0.469 / 0.342 at 0.5, 0.941 / 0.467 / 0.336
    # at 0.75; 1 s and n = 25, n = 500 at 30 s: the same within noise (benchmarks/paper.py).
    local_search_share: float = option(
        0.75, 'Share of the search time (awism-ea) for the local search on true lengths '
        'after the EA; 0 leaves it out',
        Interval(float, 0.0, 1.0))
    threads: int = option(
        1, "Threads of awism-ea's search: 2 also runs the local search on true lengths "
        'beside the EA and a second trajectory of it after the EA, on a second core',
        Interval(int, 1, 2))

    def __post_init__(self):
        check_options(self)


@dataclass(frozen=True)
class PlanParameters:
    """
    Every option of :func:`plan_tour`, with its default: the one place they are declared.

    Groups: ``ea`` (Algorithm 1), ``final`` (the final IRIS), ``fitness`` (the EA's
    fitness), ``limits`` (caps besides the budget), ``memetic`` (awism-ea's local
    search on true lengths), ``samples`` for ``'sa'`` and ``stall_time`` for all.
    Option names are unique across groups: :meth:`replace` and ``plan_tour``'s keywords
    take them flat (``population_size=50``).  The ROS node's parameters, the YAML
    file and the CLI's flags are derived from these declarations.
    """

    ea: EAParameters = field(default_factory=EAParameters)
    final: IrisParameters = field(default_factory=IrisParameters)
    fitness: FitnessParameters = field(default_factory=FitnessParameters)
    limits: SearchLimits = field(default_factory=SearchLimits)
    memetic: MemeticParameters = field(default_factory=MemeticParameters)
    samples: int = option(8, 'Headings per target of the sampling-based baseline (sa)',
                          Interval(int, 1, 4096))
    stall_time: float = option(
        0.0, 'End the search once this many seconds pass without a shorter tour (the final '
        'IRIS still runs; stop reason stalled); 0 leaves it off', Interval(float, 0.0, 86400.0))

    def __post_init__(self):
        for group, kind in _GROUPS.items():
            if not isinstance(getattr(self, group), kind):
                raise ValueError(f'{group} must be a {kind.__name__}; got '
                                 f'{getattr(self, group)!r}')
        check_options(self)

    @staticmethod
    def declared() -> dict:
        """Return every option's declaration: name -> dataclasses.Field."""
        declared = {}
        for group in fields(PlanParameters):
            kind = _GROUPS.get(group.name)
            declared.update({f.name: f for f in fields(kind)} if kind is not None
                            else {group.name: group})
        return declared

    def options(self) -> dict:
        """Return every option's value: name -> value."""
        values = {}
        for group in fields(self):
            value = getattr(self, group.name)
            values.update({f.name: getattr(value, f.name) for f in fields(value)}
                          if group.name in _GROUPS else {group.name: value})
        return values

    def replace(self, **options) -> 'PlanParameters':
        """
        Return a copy with the given options (flat names) changed, validated.

        :raises ValueError: on unknown names and invalid values.
        """
        unknown = set(options) - set(self.declared())
        if unknown:
            raise ValueError(f'unknown option(s): {", ".join(sorted(unknown))}')
        changes = {}
        for group, kind in _GROUPS.items():
            names = {f.name for f in fields(kind)} & set(options)
            if names:
                changes[group] = replace(getattr(self, group),
                                         **{name: options[name] for name in names})
        for name in _TOP_LEVEL & set(options):
            changes[name] = options[name]
        return replace(self, **changes)


_GROUPS = {'ea': EAParameters, 'final': IrisParameters, 'fitness': FitnessParameters,
           'limits': SearchLimits, 'memetic': MemeticParameters}
# Options of their own, outside the groups.
_TOP_LEVEL = {f.name for f in fields(PlanParameters)} - set(_GROUPS)
# The option groups each method reads (an option of its own is a group of one).
_METHOD_GROUPS = {
    **dict.fromkeys(EA_METHODS, ('ea', 'final', 'fitness', 'limits', 'stall_time')),
    'awism-ea': ('ea', 'final', 'fitness', 'limits', 'memetic', 'stall_time'),
    'baseline': ('final', 'stall_time'), 'aa': ('stall_time',),
    'sa': ('samples', 'stall_time'),
}


def check_plan_options(method: str, parameters: PlanParameters | None = None,
                       options: dict | None = None) -> PlanParameters:
    """
    Return ``parameters`` (None: the defaults) with ``options`` applied, for ``method``.

    :raises ValueError: on an unknown method, an option ``method`` does not read, or an
        invalid value.
    """
    if method not in METHODS:
        raise ValueError(f'method must be one of {METHODS}; got {method!r}')
    if parameters is None:
        parameters = PlanParameters()
    elif not isinstance(parameters, PlanParameters):
        raise ValueError(f'parameters must be a PlanParameters or None; got {parameters!r}')
    options = options or {}
    valid = method_options(method)
    unknown = set(options) - set(valid)
    if unknown:
        raise ValueError(f'unknown option(s) for {method!r}: {", ".join(sorted(unknown))}; '
                         f'valid: {", ".join(sorted(valid)) or "none"}')
    return parameters.replace(**options)


def method_options(method: str) -> tuple:
    """Return the names of the options ``method`` reads, in declaration order."""
    names = []
    for group in _METHOD_GROUPS[method]:
        kind = _GROUPS.get(group)
        names += [f.name for f in fields(kind)] if kind is not None else [group]
    return tuple(names)
