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
Argument checks shared by every entry point: each raises ValueError naming the argument.

Integers must be integers (Python or numpy, not bool, not 2.0); numbers may be any real
type numpy understands (float32 included) and are returned as float.  A parameter
object declares each option with :func:`option` (default, description, constraint);
:func:`check_options` validates an instance against those declarations, and the node's
parameters, the CLI's flags and the tests read the same declarations.
"""

from dataclasses import dataclass, field, fields
import math
from numbers import Integral, Real

import numpy as np

# Coordinates at or above this (m) would overflow squared distances.
MAX_COORDINATE = 1e150


@dataclass(frozen=True)
class Interval:
    """
    Integers (``kind`` int) or finite numbers (``kind`` float) within [low, high].

    ``None`` leaves a side unbounded; ``open_low`` excludes ``low`` itself;
    ``optional`` also admits None (no value: "no cap").
    """

    kind: type
    low: float | None = None
    high: float | None = None
    open_low: bool = False
    optional: bool = False

    def describe(self) -> str:
        """Say what is accepted, as the error messages do."""
        if self.kind is int:
            if self.high is not None:
                text = f'an integer in [{self.low}, {self.high}]'
            elif self.low == 1:
                text = 'a positive integer'
            else:
                text = f'an integer >= {self.low}'
        elif self.high is not None:
            text = f'a number in {"(" if self.open_low else "["}{self.low:g}, {self.high:g}]'
        elif self.low == 0 and self.open_low:
            text = 'a positive finite number'
        elif self.low is not None:
            text = f'a finite number {">" if self.open_low else ">="} {self.low:g}'
        else:
            text = 'a finite number'
        return text + (' or None' if self.optional else '')

    def check(self, value, name: str):
        """Return ``value`` as int or float if accepted, else raise ValueError."""
        if value is None and self.optional:
            return None
        if self.kind is int:
            accepted = not isinstance(value, bool) and isinstance(value, Integral)
            number = int(value) if accepted else None
        else:
            accepted = not isinstance(value, (bool, np.bool_)) and \
                isinstance(value, (Real, np.floating, np.integer))
            number = float(value) if accepted else None
            accepted = accepted and bool(np.isfinite(number))
        if accepted and self.low is not None:
            accepted = number > self.low if self.open_low else number >= self.low
        if accepted and self.high is not None:
            accepted = number <= self.high
        if not accepted:
            raise ValueError(f'{name} must be {self.describe()}; got {value!r}')
        return number


@dataclass(frozen=True)
class Choice:
    """One of ``options`` (strings)."""

    options: tuple

    def describe(self) -> str:
        """Say what is accepted."""
        return 'one of ' + ', '.join(self.options)

    def check(self, value, name: str):
        """Return ``value`` if it is one of the options, else raise ValueError."""
        if not isinstance(value, str) or value not in self.options:
            raise ValueError(f'{name} must be {self.describe()}; got {value!r}')
        return value


@dataclass(frozen=True)
class Flag:
    """True or False (numpy booleans included)."""

    def describe(self) -> str:
        """Say what is accepted."""
        return 'True or False'

    def check(self, value, name: str):
        """Return ``value`` as bool if it is a boolean, else raise ValueError."""
        if not isinstance(value, (bool, np.bool_)):
            raise ValueError(f'{name} must be {self.describe()}; got {value!r}')
        return bool(value)


@dataclass(frozen=True)
class Text:
    """Any string."""

    def describe(self) -> str:
        """Say what is accepted."""
        return 'a string'

    def check(self, value, name: str):
        """Return ``value`` if it is a string, else raise ValueError."""
        if not isinstance(value, str):
            raise ValueError(f'{name} must be {self.describe()}; got {value!r}')
        return value


def option(default, description: str, constraint=None, *, node: bool = True):
    """
    Declare one field of a parameter object: its default, description and constraint.

    ``constraint`` (an :class:`Interval`, :class:`Choice`, :class:`Flag` or
    :class:`Text`; None: checked by its user) validates every value; ``node`` False
    keeps it off the ROS node's parameters (values no YAML file can hold, or options
    that would break the node's time budget).
    """
    return field(default=default, metadata={'description': description,
                                            'constraint': constraint, 'node': node})


def check_options(instance) -> None:
    """Validate and normalise every declared field of a frozen parameter object in place."""
    for declared in fields(instance):
        constraint = declared.metadata.get('constraint')
        if constraint is not None:
            value = constraint.check(getattr(instance, declared.name), declared.name)
            object.__setattr__(instance, declared.name, value)


def check_integer(value, name: str, minimum: int = 1) -> int:
    """Return ``value`` as int if it is an integer >= ``minimum``."""
    return Interval(int, minimum).check(value, name)


def check_positive_number(value, name: str) -> float:
    """Return ``value`` as float if it is finite and > 0."""
    return Interval(float, 0.0, open_low=True).check(value, name)


def check_nonnegative_number(value, name: str) -> float:
    """Return ``value`` as float if it is finite and >= 0."""
    return Interval(float, 0.0).check(value, name)


def check_points(points, name: str = 'points', altitudes: bool = False) -> np.ndarray:
    """
    Return ``points`` as an (n, 2) float64 array; ValueError naming ``name`` if not valid.

    ``altitudes``: an (n, 3) array of x, y, z is accepted too (and returned so).
    """
    pts = np.asarray(points, dtype=np.float64)
    if pts.ndim != 2 or pts.shape[1] not in ((2, 3) if altitudes else (2,)):
        shape = 'an (n, 2) array of x, y' + (' or (n, 3) of x, y, z' if altitudes else '')
        raise ValueError(f'{name} must be {shape}; got shape {pts.shape}')
    if pts.shape[0] == 0:
        raise ValueError(f'{name} is empty: at least one location is needed')
    finite = np.all(np.isfinite(pts), axis=1)
    if not np.all(finite):
        bad = int(np.flatnonzero(~finite)[0])
        raise ValueError(f'{name} must be finite; point {bad} is {pts[bad].tolist()}')
    huge = np.any(np.abs(pts) >= MAX_COORDINATE, axis=1)
    if np.any(huge):
        # Squared distances of such coordinates overflow to inf.
        bad = int(np.flatnonzero(huge)[0])
        raise ValueError(f'{name} must lie within {MAX_COORDINATE:g} m of the origin; point '
                         f'{bad} is {pts[bad].tolist()}')
    return pts


def check_sequence(sequence, n: int) -> np.ndarray:
    """Return ``sequence`` as int64; ValueError unless it is a permutation of range(n)."""
    seq = np.asarray(sequence)
    if seq.ndim != 1 or seq.shape[0] != n:
        raise ValueError(f'sequence must list each of the {n} locations once; got shape '
                         f'{seq.shape}')
    # Floats are accepted when they are whole numbers (NaN compares unequal).
    if seq.dtype.kind not in 'iuf' or not np.all(seq == np.round(seq)):
        raise ValueError('sequence must hold integer indices')
    seq = seq.astype(np.int64)
    if not np.array_equal(np.sort(seq), np.arange(n)):
        raise ValueError(f'sequence must be a permutation of range({n})')
    return seq


def check_heading_intervals(intervals, n: int, name: str = 'heading_intervals') -> np.ndarray:
    """
    Return ``intervals`` as an (n, 2) array of (low in [0, 2 pi), width in [0, 2 pi]).

    Each row is (low, width) in radians, counter-clockwise from low; a width of 2 pi
    or more leaves the heading free (stored as 2 pi).  ValueError naming ``name`` on
    a wrong shape, a non-finite entry or a negative width.
    """
    values = np.asarray(intervals, dtype=np.float64)
    if values.shape != (n, 2):
        raise ValueError(f'{name} must be an ({n}, 2) array of (low, width) radians; got '
                         f'shape {values.shape}')
    finite = np.all(np.isfinite(values), axis=1)
    if not np.all(finite):
        bad = int(np.flatnonzero(~finite)[0])
        raise ValueError(f'{name} must be finite; row {bad} is {values[bad].tolist()}')
    negative = values[:, 1] < 0.0
    if np.any(negative):
        bad = int(np.flatnonzero(negative)[0])
        raise ValueError(f'{name} widths must be >= 0; row {bad} is {values[bad].tolist()}')
    return np.column_stack([np.mod(values[:, 0], 2.0 * math.pi),
                            np.minimum(values[:, 1], 2.0 * math.pi)])


def check_pose(pose, name: str) -> tuple:
    """
    Return ``pose`` as a tuple of finite floats; ValueError naming ``name``.

    A pose is (x, y, heading) in metres and radians, or (x, y, heading, z).
    """
    try:
        values = tuple(float(v) for v in pose)
    except (TypeError, ValueError):
        raise ValueError(f'{name} must be a pose (x, y, heading[, z]); got {pose!r}') from None
    if len(values) not in (3, 4):
        raise ValueError(f'{name} must be a pose (x, y, heading[, z]); got {len(values)} '
                         'values')
    if not all(math.isfinite(v) for v in values):
        raise ValueError(f'{name} must be finite; got {values}')
    if max(abs(values[0]), abs(values[1])) >= MAX_COORDINATE:
        raise ValueError(f'{name} must lie within {MAX_COORDINATE:g} m of the origin; got '
                         f'{values}')
    return values
