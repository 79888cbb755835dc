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
type numpy understands (float32 included) and are returned as float.
"""

from numbers import Integral, Real

import numpy as np

# Coordinates at or above this (m) would overflow squared distances.
MAX_COORDINATE = 1e150


def check_integer(value, name: str, minimum: int = 1) -> int:
    """Return ``value`` as int if it is an integer >= ``minimum``."""
    if isinstance(value, bool) or not isinstance(value, Integral) or value < minimum:
        wanted = 'a positive integer' if minimum == 1 else f'an integer >= {minimum}'
        raise ValueError(f'{name} must be {wanted}; got {value!r}')
    return int(value)


def _real(value, name, wanted):
    if isinstance(value, bool) or not isinstance(value, (Real, np.floating, np.integer)):
        raise ValueError(f'{name} must be {wanted}; got {value!r}')
    return float(value)


def check_positive_number(value, name: str) -> float:
    """Return ``value`` as float if it is finite and > 0."""
    number = _real(value, name, 'a positive finite number')
    if not (np.isfinite(number) and number > 0.0):
        raise ValueError(f'{name} must be a positive finite number; got {value!r}')
    return number


def check_nonnegative_number(value, name: str) -> float:
    """Return ``value`` as float if it is finite and >= 0."""
    number = _real(value, name, 'a finite number >= 0')
    if not (np.isfinite(number) and number >= 0.0):
        raise ValueError(f'{name} must be a finite number >= 0; got {value!r}')
    return number


def check_points(points) -> np.ndarray:
    """Return ``points`` as an (n, 2) float64 array; ValueError if empty or not finite."""
    pts = np.asarray(points, dtype=np.float64)
    if pts.ndim != 2 or pts.shape[1] != 2:
        raise ValueError(f'points must be an (n, 2) array of x, y; got shape {pts.shape}')
    if pts.shape[0] == 0:
        raise ValueError('points is empty: at least one location is needed')
    finite = np.all(np.isfinite(pts), axis=1)
    if not np.all(finite):
        bad = int(np.flatnonzero(~finite)[0])
        raise ValueError(f'points must be finite; point {bad} is {pts[bad].tolist()}')
    huge = np.any(np.abs(pts) >= MAX_COORDINATE, axis=1)
    if np.any(huge):
        # Squared distances of such coordinates overflow to inf.
        bad = int(np.flatnonzero(huge)[0])
        raise ValueError(f'points must lie within {MAX_COORDINATE:g} m of the origin; point '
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
