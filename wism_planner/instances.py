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
Target sets: the paper's random instances, our stress cases and target files.

Target files hold ``x y`` or ``id x y`` rows.  Lengths are in turning radii where
the functions say so (scale them by the vehicle's turning radius).
"""

import math
import re

import numpy as np

from .validation import check_integer, check_positive_number


def random_instance(n: int, density: float = 1.0, seed=None) -> np.ndarray:
    """
    Return n targets uniform in a square of side sqrt(n / density), centred at 0.

    This is the generator of the paper's benchmark (section VI): density is targets
    per square turning radius.  ``seed`` is anything ``np.random.default_rng`` takes.
    """
    n = check_integer(n, 'n')
    density = check_positive_number(density, 'density')
    side = math.sqrt(int(n) / density)
    return np.random.default_rng(seed).uniform(-side / 2, side / 2, (int(n), 2))


def clustered_instance(clusters: int, per_cluster: int, spacing: float = 0.01,
                       density: float = 1.0, seed=None) -> np.ndarray:
    """
    Return tight clusters: ``per_cluster`` targets ``spacing`` apart around random centres.

    The centres are a :func:`random_instance` of ``clusters`` at ``density``; each
    cluster's targets lie on a small random grid of pitch ``spacing`` (turning radii).
    """
    clusters = check_integer(clusters, 'clusters')
    per_cluster = check_integer(per_cluster, 'per_cluster')
    spacing = check_positive_number(spacing, 'spacing')
    rng = np.random.default_rng(seed)
    centres = random_instance(clusters, density, rng)
    side = math.ceil(math.sqrt(per_cluster))
    grid = np.stack(np.divmod(np.arange(side * side), side), axis=1) * spacing
    points = [centre + grid[rng.permutation(side * side)[:per_cluster]] for centre in centres]
    return np.concatenate(points)


def collinear_instance(n: int, spacing: float = 0.01) -> np.ndarray:
    """Return ``n`` targets on the x axis, ``spacing`` turning radii apart."""
    n = check_integer(n, 'n')
    spacing = check_positive_number(spacing, 'spacing')
    return np.stack([np.arange(n) * spacing, np.zeros(n)], axis=1)


def survey_instance(rows: int, per_row: int, along: float = 0.3,
                    between: float = 0.4) -> np.ndarray:
    """
    Return survey rows: ``rows`` parallel lines of ``per_row`` targets.

    Targets are ``along`` turning radii apart within a row and rows ``between`` apart,
    as a lawn-mower coverage pattern gives them.
    """
    rows = check_integer(rows, 'rows')
    per_row = check_integer(per_row, 'per_row')
    along = check_positive_number(along, 'along')
    between = check_positive_number(between, 'between')
    y, x = np.divmod(np.arange(rows * per_row), per_row)
    return np.stack([x * along, y * between], axis=1).astype(np.float64)


class TargetFileError(ValueError):
    """A target file that cannot be read; the message names the line."""


_SEPARATOR = re.compile(r'[,\s;]+')


def _number(field):
    """Return the field as a float, or None."""
    try:
        return float(field)
    except ValueError:
        return None


#: Header names of a target file's columns (case-insensitive); ``yaw`` means heading.
TARGET_COLUMNS = ('id', 'x', 'y', 'z', 'heading', 'yaw')


def _columns(path, number, names):
    """Return {column: index} of a header naming the columns, or None for another header."""
    names = [name.lower() for name in names]
    if not {'x', 'y'} <= set(names):
        return None
    unknown = [name for name in names if name not in TARGET_COLUMNS]
    if unknown or len(set(names)) != len(names) or {'heading', 'yaw'} <= set(names):
        raise TargetFileError(f'{path}:{number}: a header naming x and y may name only '
                              f'{", ".join(TARGET_COLUMNS)}, each once; got {names}')
    return {('heading' if name == 'yaw' else name): i for i, name in enumerate(names)}


def read_targets(path, headings: bool = False):
    """
    Read targets from a text file: one ``x y`` or ``id x y`` row per target.

    Values may be separated by commas, semicolons or white space; ``#`` starts a
    comment; a first row of names only (no field a number) is taken as a header.  A
    header that names ``x`` and ``y`` says where the columns are, and may name
    ``id``, ``z`` (altitude: the points are then (n, 3)) and ``heading`` (or ``yaw``,
    radians) too.  A UTF-8 byte-order mark (as spreadsheets write) is skipped.

    :param headings: also return the heading column: (points, headings or None).
    :raises TargetFileError: naming the line of the first malformed row.
    """
    try:
        with open(path, encoding='utf-8-sig') as stream:
            lines = stream.read().splitlines()
    except (OSError, UnicodeDecodeError) as error:
        raise TargetFileError(f'{path}: cannot read: {error}') from None
    rows = []
    directions = []
    width = None
    seen_data = False
    columns = None
    for number, line in enumerate(lines, start=1):
        text = line.split('#', 1)[0].strip()
        if not text:
            continue
        fields = [f for f in _SEPARATOR.split(text) if f]
        values = [_number(f) for f in fields]
        if None in values:
            if not seen_data and all(v is None for v in values):
                seen_data = True  # a header line
                columns = _columns(path, number, fields)
                if columns is not None:
                    width = len(fields)
                continue
            raise TargetFileError(f'{path}:{number}: not a number in {line.strip()!r}')
        seen_data = True
        if columns is not None:
            if len(values) != width:
                raise TargetFileError(f'{path}:{number}: {len(values)} values where the '
                                      f'header names {width} columns')
            xy = [values[columns[name]] for name in ('x', 'y', 'z') if name in columns]
            if 'heading' in columns:
                heading = values[columns['heading']]
                if not math.isfinite(heading):
                    raise TargetFileError(f'{path}:{number}: heading must be finite')
                directions.append(heading)
            if not all(math.isfinite(v) for v in xy):
                raise TargetFileError(f'{path}:{number}: coordinates must be finite')
            rows.append(xy)
            continue
        if len(values) not in (2, 3):
            raise TargetFileError(f'{path}:{number}: expected "x y" or "id x y", got '
                                  f'{len(values)} values')
        if width is None:
            width = len(values)
        elif len(values) != width:
            raise TargetFileError(f'{path}:{number}: {len(values)} values where earlier rows '
                                  f'have {width}')
        xy = values[-2:]
        if not all(math.isfinite(v) for v in xy):
            raise TargetFileError(f'{path}:{number}: coordinates must be finite')
        rows.append(xy)
    if not rows:
        raise TargetFileError(f'{path}: no targets found')
    points = np.array(rows, dtype=np.float64)
    if not headings:
        return points
    return points, np.array(directions, dtype=np.float64) if directions else None
