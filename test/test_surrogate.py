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


import json
import os

import numpy as np
import pytest

from wism_planner.dtp import solve_dtp
from wism_planner.instances import random_instance
from wism_planner.surrogate import (DEFAULT_MODEL, feature_count, FEATURE_SETS,
                                    inversion_estimate, load_model, ModelFileError,
                                    SurrogateModel, TourEstimator, window_features)
from wism_planner.windows import WindowedIris, windows


def random_model(features='invariant', target='residual', hidden=(16, 16, 16), seed=0):
    """
    Return a model with random weights: enough for the kernels' algebraic properties.

    As deep as the shipped model, so the kernels compile for one signature only.
    """
    rng = np.random.default_rng(seed)
    sizes = (feature_count(features, 3), *hidden, 1)
    weights = tuple(rng.normal(scale=0.5, size=(b, a)).astype(np.float32)
                    for a, b in zip(sizes[:-1], sizes[1:]))
    biases = tuple(rng.normal(scale=0.1, size=b).astype(np.float32) for b in sizes[1:])
    return SurrogateModel(weights=weights, biases=biases,
                          x_mean=np.zeros(sizes[0], np.float32),
                          x_std=np.ones(sizes[0], np.float32), y_mean=1.0, y_std=2.0,
                          features=features, target=target, window_size=3)


def transform(points, angle, shift, mirror):
    c, s = np.cos(angle), np.sin(angle)
    out = points @ np.array([[c, s], [-s, c]]) + shift
    if mirror:
        out[..., 1] = -out[..., 1]
    return out


@pytest.mark.parametrize('features', ['canonical', 'invariant'])
def test_features_are_invariant_under_rigid_motions_and_mirroring(features):
    """Rotating, translating or mirroring a window does not change its canonical inputs."""
    rng = np.random.default_rng(1)
    base = rng.normal(size=(50, 4, 2)) * 3
    expected, polyline = window_features(base, features)
    for angle, shift, mirror in [(0.7, (5.0, -2.0), False), (2.9, (-1.0, 3.0), True)]:
        moved, moved_polyline = window_features(transform(base, angle, np.array(shift),
                                                          mirror), features)
        np.testing.assert_allclose(moved, expected, atol=1e-9)
        np.testing.assert_allclose(moved_polyline, polyline, rtol=1e-12)


def test_paper_features_are_centred_coordinates():
    """The paper's inputs are the eight coordinates, translated to the window's centroid."""
    window = np.array([[[1.0, 2.0], [3.0, 2.0], [3.0, 5.0], [1.0, 3.0]]])
    features, polyline = window_features(window, 'paper')
    np.testing.assert_allclose(features[0], (window[0] - [2.0, 3.0]).ravel())
    assert polyline[0] == pytest.approx(2.0 + 3.0 + np.hypot(2.0, 2.0))


@pytest.mark.parametrize('features', FEATURE_SETS)
def test_predictions_never_undercut_the_polyline(features):
    """A Dubins path is never shorter than the straight segments through its points."""
    model = random_model(features, target='cost' if features == 'paper' else 'residual')
    windows_xy = np.random.default_rng(2).normal(size=(200, 4, 2)) * 4
    _, polyline = window_features(windows_xy, features)
    assert np.all(model.predict(windows_xy) >= polyline - 1e-12)


@pytest.mark.parametrize('spacing', [0.003, 0.05, 0.5])
def test_straight_windows_cost_their_length_at_any_scale(spacing):
    """Collinear points in order cost their distance (a line is a path; none is shorter)."""
    rng = np.random.default_rng(4)
    angles = rng.uniform(-np.pi, np.pi, 50)
    steps = np.arange(4)[None, :, None] * spacing
    windows_xy = steps * np.stack([np.cos(angles), np.sin(angles)], 1)[:, None, :]
    windows_xy += rng.normal(size=(50, 1, 2))
    np.testing.assert_allclose(load_model().predict(windows_xy), 3 * spacing, rtol=1e-6)


def test_cached_estimates_equal_uncached_ones():
    """The table returns what the network computes, with and without evictions."""
    points = random_instance(60, 1.0, seed=3)
    model = random_model()
    rng = np.random.default_rng(4)
    population = np.stack([rng.permutation(60) for _ in range(30)])
    fresh = [TourEstimator(points, model).tour_estimate(seq) for seq in population]
    big = TourEstimator(points, model)
    tiny = TourEstimator(points, model, cache_size=8)
    misses = []
    for _ in range(2):
        np.testing.assert_array_equal(big.population_estimates(population), fresh)
        np.testing.assert_array_equal(tiny.population_estimates(population), fresh)
        misses.append(big.cache_info['misses'])
    # A window and its reverse share an entry: count the distinct ones independently.
    distinct = {min(tuple(w), tuple(w[::-1])) for seq in population
                for w in (np.roll(seq, -i)[:4] for i in range(60))}
    # 2^19 two-slot buckets for these few keys: no bucket overflows, so each window
    # misses once, on the first pass, and the second pass hits every time.
    assert misses == [len(distinct), len(distinct)]
    assert big.cache_info['hits'] + misses[1] == 2 * 60 * 30
    assert tiny.cache_info['filled'] <= 8


def test_estimate_is_the_mean_window_cost_and_reversal_symmetric():
    """C̃_w = (1/w) Σ window costs; reversing or rotating the sequence changes nothing."""
    points = random_instance(25, 1.0, seed=5)
    estimator = TourEstimator(points, random_model())
    seq = np.random.default_rng(6).permutation(25)
    costs = estimator.window_costs(seq)
    assert estimator.tour_estimate(seq) == pytest.approx(costs.sum() / 3, rel=1e-12)
    reverse = TourEstimator(points, random_model())
    assert reverse.tour_estimate(seq[::-1]) == pytest.approx(estimator.tour_estimate(seq),
                                                             rel=1e-12)
    np.testing.assert_allclose(np.sort(reverse.window_costs(seq[::-1])), np.sort(costs),
                               rtol=1e-12)
    assert estimator.tour_estimate(np.roll(seq, 7)) == pytest.approx(
        estimator.tour_estimate(seq), rel=1e-12)


@pytest.mark.parametrize('n', [7, 8, 9, 25])
def test_inversion_estimate_is_the_whole_sum(n):
    """A mutant's estimate from its parent's equals (1/w) Σ of its own windows, any cuts."""
    points = random_instance(n, 1.0, seed=n)
    estimator = TourEstimator(points, random_model())
    pts, model, cache, work = estimator.kernel_arguments()
    parent = np.random.default_rng(n).permutation(n)
    estimate = estimator.window_costs(parent).sum() / 3
    for i in range(n):
        for j in range(i + 1, n):
            child = parent.copy()
            child[i:j + 1] = child[i:j + 1][::-1]
            got = inversion_estimate(pts, parent, estimate, i, j, child, model, cache, work)
            assert got == pytest.approx(estimator.window_costs(child).sum() / 3, rel=1e-12)
    # Without a finite parent estimate the mutant is summed whole.
    child = parent[::-1].copy()
    got = inversion_estimate(pts, parent, np.inf, 0, n - 1, child, model, cache, work)
    assert got == pytest.approx(estimate, rel=1e-12)


def test_window_costs_match_the_model_on_the_windows():
    """Each window cost is the model's prediction on that window's points."""
    points = random_instance(12, 0.5, seed=7)
    model = random_model(features='canonical')
    estimator = TourEstimator(points, model)
    seq = np.arange(12)
    rows = windows(seq, 3)
    # The estimator predicts on the canonical orientation of each window.
    canonical = np.array([row if tuple(row) <= tuple(row[::-1]) else row[::-1]
                          for row in rows])
    np.testing.assert_allclose(estimator.window_costs(seq), model.predict(points[canonical]),
                               rtol=1e-12)


def test_turning_radius_scales_estimates():
    """Scaling the targets and the radius by s scales the estimate by s."""
    points = random_instance(30, 1.0, seed=8)
    model = random_model()
    seq = np.random.default_rng(9).permutation(30)
    unit = TourEstimator(points, model).tour_estimate(seq)
    assert TourEstimator(points * 2.5, model, turning_radius=2.5).tour_estimate(seq) == \
        pytest.approx(2.5 * unit, rel=1e-12)


def test_estimator_validates_its_input():
    """Bad points, sequences, populations and options raise ValueError."""
    model = random_model()
    with pytest.raises(ValueError):
        TourEstimator([[0.0, 0.0]], model)
    with pytest.raises(ValueError):
        TourEstimator([[0.0, 0.0], [np.nan, 1.0]], model)
    with pytest.raises(ValueError):
        TourEstimator(np.zeros((3, 2)), model, turning_radius=0.0)
    with pytest.raises(ValueError):
        TourEstimator(np.eye(2), model, cache_size=0)
    estimator = TourEstimator(random_instance(5, 1.0, seed=1), model)
    with pytest.raises(ValueError):
        estimator.tour_estimate([0, 1, 2, 3, 3])
    with pytest.raises(ValueError):
        estimator.population_estimates(np.zeros((2, 4), dtype=int))
    with pytest.raises(TypeError):
        TourEstimator(np.eye(2), model='not a model')


def test_save_load_round_trip_is_bit_exact(tmp_path):
    """Weights, scaling and metadata survive a round trip; predictions are identical."""
    model = random_model(features='canonical', hidden=(8, 4, 4))
    model = SurrogateModel(weights=model.weights, biases=model.biases, x_mean=model.x_mean,
                           x_std=model.x_std, y_mean=0.25, y_std=1.5, features='canonical',
                           target='residual', metadata={'note': 'round trip'})
    path = tmp_path / 'model.npz'
    model.save(path)
    loaded = load_model(path)
    for a, b in zip(model.weights + model.biases, loaded.weights + loaded.biases):
        assert a.dtype == b.dtype
        np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(loaded.x_mean, model.x_mean)
    assert (loaded.y_mean, loaded.y_std, loaded.features, loaded.target, loaded.metadata) == \
        (0.25, 1.5, 'canonical', 'residual', {'note': 'round trip'})
    windows_xy = np.random.default_rng(3).normal(size=(20, 4, 2))
    np.testing.assert_array_equal(loaded.predict(windows_xy), model.predict(windows_xy))


def test_bad_model_files_raise_clear_errors(tmp_path):
    """Missing, foreign and inconsistent files raise ModelFileError (a ValueError)."""
    with pytest.raises(ModelFileError, match='does not exist'):
        load_model(tmp_path / 'missing.npz')
    junk = tmp_path / 'junk.npz'
    junk.write_bytes(os.urandom(256))
    with pytest.raises(ModelFileError, match='not a model file'):
        load_model(junk)
    other = tmp_path / 'other.npz'
    np.savez(other, a=np.zeros(3))
    with pytest.raises(ModelFileError, match='header'):
        load_model(other)
    good = tmp_path / 'good.npz'
    random_model().save(good)
    with np.load(good) as data:
        arrays = dict(data)
    header = json.loads(str(arrays['header']))
    broken = dict(arrays, weight_1=np.zeros((16, 3), np.float32))  # layer 1 takes 16 inputs
    np.savez(tmp_path / 'shapes.npz', **broken)
    with pytest.raises(ModelFileError, match='layer 1'):
        load_model(tmp_path / 'shapes.npz')
    header['format'] = 'something-else'
    np.savez(tmp_path / 'format.npz', **dict(arrays, header=np.array(json.dumps(header))))
    with pytest.raises(ModelFileError, match='format'):
        load_model(tmp_path / 'format.npz')
    nan = dict(arrays, bias_0=np.full(16, np.nan, np.float32))
    np.savez(tmp_path / 'nan.npz', **nan)
    with pytest.raises(ModelFileError, match='non-finite'):
        load_model(tmp_path / 'nan.npz')


def test_shipped_model_is_small_and_predicts_open_iris_costs():
    """The installed model loads by default, is <= 2 MB and is accurate on fresh windows."""
    assert DEFAULT_MODEL.stat().st_size <= 2 * 1024 * 1024
    model = load_model()
    assert model.window_size == 3
    windows_xy = np.random.default_rng(12345).normal(size=(60, 4, 2))
    labels = np.array([solve_dtp(w, np.arange(4), closed=False, gap_tolerance=1e-3).cost
                       for w in windows_xy])
    relative = np.abs(model.predict(windows_xy) - labels) / labels
    assert relative.mean() < 0.03


def test_shipped_model_ranks_tours_like_wiris():
    """On one instance, surrogate and open-IRIS windowed estimates agree closely."""
    points = random_instance(30, 1.0, seed=11)
    rng = np.random.default_rng(12)
    sequences = [rng.permutation(30) for _ in range(12)]
    surrogate = TourEstimator(points).population_estimates(np.stack(sequences))
    wiris = WindowedIris(points, k_max=64)
    exact = np.array([wiris.tour_estimate(seq) for seq in sequences])
    np.testing.assert_allclose(surrogate, exact, rtol=0.05)
    assert np.corrcoef(surrogate, exact)[0, 1] > 0.9
