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


"""Target sets: the paper's random instances and target files (``x y`` or ``id x y`` rows)."""

import math
import re

import numpy as np


def random_instance(n: int, density: float = 1.0, seed=None) -> np.ndarray:
    """
    Return n targets uniform in a square of side sqrt(n / density), centred at 0.

    This is the generator of the paper's benchmark (section VI): density is targets
    per square turning radius.  ``seed`` is anything ``np.random.default_rng`` takes.
    """
    if isinstance(n, bool) or int(n) != n or n < 1:
        raise ValueError(f'n must be a positive integer; got {n!r}')
    density = float(density)
    if not (math.isfinite(density) and density > 0.0):
        raise ValueError(f'density must be a positive finite number; got {density!r}')
    side = math.sqrt(int(n) / density)
    return np.random.default_rng(seed).uniform(-side / 2, side / 2, (int(n), 2))


class TargetFileError(ValueError):
    """A target file that cannot be read; the message names the line."""


_SEPARATOR = re.compile(r'[,\s;]+')


def read_targets(path) -> np.ndarray:
    """
    Read targets from a text file: one ``x y`` or ``id x y`` row per target.

    Values may be separated by commas, semicolons or white space; ``#`` starts a
    comment; a first row that is not numeric is taken as a header.

    :raises TargetFileError: naming the line of the first malformed row.
    """
    try:
        with open(path, encoding='utf-8') as stream:
            lines = stream.read().splitlines()
    except (OSError, UnicodeDecodeError) as error:
        raise TargetFileError(f'{path}: cannot read: {error}') from None
    rows = []
    width = None
    seen_data = False
    for number, line in enumerate(lines, start=1):
        text = line.split('#', 1)[0].strip()
        if not text:
            continue
        fields = [f for f in _SEPARATOR.split(text) if f]
        try:
            values = [float(f) for f in fields]
        except ValueError:
            if not seen_data and not rows:
                seen_data = True  # a header line
                continue
            raise TargetFileError(f'{path}:{number}: not a number in {line.strip()!r}') from None
        seen_data = True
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
    return np.array(rows, dtype=np.float64)
