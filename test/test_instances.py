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


"""Instance generators and target files."""

import math

import numpy as np
import pytest

from wism_planner.instances import (clustered_instance, collinear_instance, random_instance,
                                    read_targets, survey_instance, TargetFileError)


def write(tmp_path, text, name='targets.txt'):
    path = tmp_path / name
    path.write_text(text, encoding='utf-8')
    return path


@pytest.mark.parametrize('text', [
    '0 0\n3 1.5\n-2 4\n',
    '1 0 0\n2 3 1.5\n3 -2 4\n',
    'x,y\n0,0\n3,1.5\n-2,4\n',
    '# a comment\nid x y\n1, 0, 0  # first\n\n2; 3; 1.5\n3\t-2\t4\n',
])
def test_read_targets_formats(tmp_path, text):
    """Rows 'x y' or 'id x y', any separator, comments and a header all read the same."""
    points = read_targets(write(tmp_path, text))
    np.testing.assert_array_equal(points, [[0, 0], [3, 1.5], [-2, 4]])


@pytest.mark.parametrize('text', ['0 0\n3 1.5\n-2 4\n', 'x;y\n0;0\n3;1.5\n-2;4\n'])
def test_a_byte_order_mark_loses_no_target(tmp_path, text):
    """Spreadsheets start UTF-8 files with a BOM: the first row still reads."""
    path = tmp_path / 'bom.csv'
    path.write_bytes(b'\xef\xbb\xbf' + text.encode('utf-8'))
    np.testing.assert_array_equal(read_targets(path), [[0, 0], [3, 1.5], [-2, 4]])


@pytest.mark.parametrize('text, message', [
    ('0 0\n1 x\n', ':2: not a number'),
    ('0 0\n1 2 3 4\n', ':2: expected'),
    ('0 0\n1 2 3\n', ':2: 3 values'),
    ('0 0\n1 nan\n', ':2: coordinates must be finite'),
    ('# nothing\n', 'no targets'),
    # A typo in the first row is not a header: it would drop a target silently.
    ('0x10 0\n1 2\n', ':1: not a number'),
    ('x 0\n1 2\n', ':1: not a number'),
])
def test_read_targets_errors_name_the_line(tmp_path, text, message):
    """Malformed files raise TargetFileError naming the line."""
    with pytest.raises(TargetFileError, match=message):
        read_targets(write(tmp_path, text))


def test_random_instance_is_the_papers_square():
    """The points fill [-b/2, b/2]^2 with b = sqrt(n/d) and are reproducible from the seed."""
    points = random_instance(400, 4.0, seed=3)
    assert points.shape == (400, 2)
    assert np.all(np.abs(points) <= 5.0)
    assert np.ptp(points[:, 0]) > 9.0
    np.testing.assert_array_equal(points, random_instance(400, 4.0, seed=3))
    with pytest.raises(ValueError):
        random_instance(0)
    with pytest.raises(ValueError):
        random_instance(5, density=-1.0)


def test_clusters_are_grids_of_the_spacing_around_random_centres():
    """Within a cluster, neighbours are spacing apart (a grid); clusters lie far apart."""
    points = clustered_instance(4, 5, spacing=0.01, density=0.05, seed=2)
    assert points.shape == (20, 2)
    for cluster in points.reshape(4, 5, 2):
        offsets = (cluster - cluster.min(axis=0)) / 0.01
        np.testing.assert_allclose(offsets, np.round(offsets), atol=1e-6)
        assert np.all(np.ptp(cluster, axis=0) <= 0.02 + 1e-12)  # a 3 x 3 grid at most
    np.testing.assert_array_equal(points, clustered_instance(4, 5, spacing=0.01, density=0.05,
                                                             seed=2))


def test_collinear_and_survey_rows_have_their_spacings():
    line = collinear_instance(7, spacing=0.01)
    assert np.all(line[:, 1] == 0.0)
    np.testing.assert_allclose(np.diff(line[:, 0]), 0.01)
    rows = survey_instance(3, 4, along=0.3, between=0.4)
    assert rows.shape == (12, 2)
    for k, row in enumerate(rows.reshape(3, 4, 2)):
        np.testing.assert_allclose(row[:, 1], 0.4 * k)
        np.testing.assert_allclose(np.diff(row[:, 0]), 0.3)


@pytest.mark.parametrize('call, name', [
    (lambda: clustered_instance(0, 3), 'clusters'),
    (lambda: clustered_instance(2, 3, spacing=0.0), 'spacing'),
    (lambda: collinear_instance(4, spacing=-1.0), 'spacing'),
    (lambda: survey_instance(2, 2.5), 'per_row'),
    (lambda: survey_instance(2, 2, between=math.nan), 'between'),
])
def test_generators_name_the_bad_argument(call, name):
    with pytest.raises(ValueError, match=f'^{name} must be'):
        call()


def test_hard_instances_are_finite_point_sets(hard_instance):
    """The shared instances (conftest) are what every layer expects: (n, 2), finite."""
    assert hard_instance.ndim == 2 and hard_instance.shape[1] == 2
    assert len(hard_instance) >= 1 and np.all(np.isfinite(hard_instance))
