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
import sys

import numpy as np
import pytest

from support import dense_optimum
from wism_planner.cli import train_main
from wism_planner.dtp import solve_dtp
from wism_planner.surrogate import load_model, TourEstimator
from wism_planner.training import (ChunkFailure, generate_dataset, label_windows,
                                   load_dataset, sample_windows)


def test_sampled_windows_follow_the_requested_distribution():
    """'normal' is i.i.d. N(0, 1); 'log-scale' spreads the window scales over 0.1 .. 10."""
    rng = np.random.default_rng(0)
    normal = sample_windows(rng, 20000, 'normal')
    assert normal.shape == (20000, 4, 2)
    assert abs(normal.mean()) < 0.02 and abs(normal.std() - 1.0) < 0.02
    spread = sample_windows(rng, 20000, 'log-scale').std(axis=(1, 2))
    assert np.quantile(spread, 0.05) < 0.3 and np.quantile(spread, 0.95) > 3.0
    with pytest.raises(ValueError):
        sample_windows(rng, 5, 'uniform')


def test_labels_bracket_the_dense_optimum_of_each_window():
    """Lower bound <= optimum <= dense DP; the cost within the gap tolerance of the bound."""
    windows_xy = sample_windows(np.random.default_rng(1), 8)
    cost, lower_bound = label_windows(windows_xy, gap_tolerance=1e-2)
    for w, c, lb in zip(windows_xy, cost, lower_bound):
        reference = dense_optimum(w, np.arange(4), 1.0, 180, closed=False)
        assert lb <= reference + 1e-9
        # (c - lb) / c <= 1 % and lb <= optimum <= reference.
        assert c <= reference / (1 - 1e-2) + 1e-9 and c >= lb


def test_batch_labels_are_the_timed_iris_of_each_window():
    """The numba batch gives each window the timed solve_dtp's cost and bound."""
    windows_xy = sample_windows(np.random.default_rng(2), 6, 'log-scale', window_size=3)
    cost, lower_bound = label_windows(windows_xy, k_max=256, gap_tolerance=1e-3)
    for w, c, lb in zip(windows_xy, cost, lower_bound):
        reference = solve_dtp(w, np.arange(4), closed=False, k_max=256, gap_tolerance=1e-3,
                              time_limit=1e6)
        assert c == pytest.approx(reference.cost, rel=1e-12)
        assert lb == pytest.approx(reference.lower_bound, rel=1e-12)
    with pytest.raises(ValueError, match='windows_xy'):
        label_windows(np.zeros((3, 4)))
    bad = windows_xy.copy()
    bad[2, 1, 0] = np.nan
    with pytest.raises(ValueError, match='windows_xy must be finite'):
        label_windows(bad)
    empty_cost, empty_bound = label_windows(np.zeros((0, 4, 2)))
    assert empty_cost.shape == empty_bound.shape == (0,)
    with pytest.raises(ValueError, match='k_max'):
        label_windows(windows_xy, k_max=0)


def test_generation_is_chunked_reproducible_and_resumes(tmp_path):
    """An interrupted run (a missing chunk) finishes to the same data as a whole run."""
    options = {'samples': 50, 'chunk_size': 20, 'seed': 7, 'workers': 1, 'k_max': 64,
               'progress': False}
    meta = generate_dataset(tmp_path / 'a', **options)
    assert meta['samples'] == 50 and meta['k_max'] == 64
    first = load_dataset(tmp_path / 'a')
    assert first['points'].shape == (50, 4, 2)
    (tmp_path / 'a' / 'chunk-00001.npz').unlink()
    with pytest.raises(ValueError, match='incomplete'):
        load_dataset(tmp_path / 'a')
    generate_dataset(tmp_path / 'a', **options)
    again = load_dataset(tmp_path / 'a')
    for key in ('points', 'cost', 'lower_bound'):
        np.testing.assert_array_equal(again[key], first[key])
    with pytest.raises(ValueError, match='other settings'):
        generate_dataset(tmp_path / 'a', **dict(options, seed=8))
    with pytest.raises(ValueError):
        generate_dataset(tmp_path / 'b', **dict(options, samples=0))


RAY_OPTIONS = {'samples': 50, 'chunk_size': 20, 'seed': 11, 'workers': 2, 'k_max': 64,
               'progress': False}


def assert_same_data(folder, other):
    a, b = load_dataset(folder), load_dataset(other)
    for key in ('points', 'cost', 'lower_bound'):
        np.testing.assert_array_equal(a[key], b[key])


@pytest.mark.ray
def test_ray_labels_the_same_data_as_local_processes(tmp_path, ray_instance):
    """Chunk i comes from the seed (seed, i) wherever it runs: the arrays are identical."""
    generate_dataset(tmp_path / 'local', **RAY_OPTIONS)
    assert train_main(['dataset', str(tmp_path / 'ray'), '--samples', '50', '--chunk-size',
                       '20', '--seed', '11', '--workers', '2', '--k-max', '64', '--quiet',
                       '--ray', 'local']) == 0
    assert_same_data(tmp_path / 'local', tmp_path / 'ray')


@pytest.mark.ray
def test_a_ray_task_that_fails_once_is_retried(tmp_path, ray_instance, fail_chunks):
    """Chunk 1 fails on its first try (leaving a mark): the data is complete and the same."""
    marks = tmp_path / 'marks'
    marks.mkdir()
    fail_chunks([1], marks)
    generate_dataset(tmp_path / 'ray', ray_address='local', **RAY_OPTIONS)
    assert (marks / 'chunk-1').exists()
    fail_chunks([])
    generate_dataset(tmp_path / 'local', **RAY_OPTIONS)
    assert_same_data(tmp_path / 'local', tmp_path / 'ray')


@pytest.mark.ray
def test_a_chunk_that_keeps_failing_is_named_and_the_rest_kept(tmp_path, ray_instance,
                                                               fail_chunks):
    """Ray gives up on chunk 2 after its retries; chunks 0, 1 are written; a rerun resumes."""
    fail_chunks([2])
    with pytest.raises(ChunkFailure, match=r'1 of 3 chunks failed \(indices 2\)'):
        generate_dataset(tmp_path / 'ray', ray_address='local', **RAY_OPTIONS)
    assert sorted(p.name for p in (tmp_path / 'ray').glob('chunk-*')) == [
        'chunk-00000.npz', 'chunk-00001.npz']
    fail_chunks([])
    generate_dataset(tmp_path / 'ray', ray_address='local', **RAY_OPTIONS)
    generate_dataset(tmp_path / 'local', **RAY_OPTIONS)
    assert_same_data(tmp_path / 'local', tmp_path / 'ray')


def test_a_failing_local_chunk_is_named_too(tmp_path, fail_chunks, capsys):
    """Without Ray, a chunk that raises is reported (exit 1) and the others written."""
    fail_chunks([0])
    assert train_main(['dataset', str(tmp_path / 'd'), '--samples', '50', '--chunk-size',
                       '20', '--workers', '2', '--k-max', '64', '--quiet']) == 1
    assert 'indices 0' in capsys.readouterr().err
    assert len(list((tmp_path / 'd').glob('chunk-*'))) == 2


def test_ray_address_without_ray_installed_says_how_to_install(tmp_path, monkeypatch, capsys):
    monkeypatch.setitem(sys.modules, 'ray', None)
    assert train_main(['dataset', str(tmp_path / 'd'), '--samples', '5', '--ray',
                       'local']) == 2
    assert "pip install -e '.[ray]'" in capsys.readouterr().err
    assert train_main(['dataset', str(tmp_path / 'd'), '--samples', '5', '--ray',
                       'cluster']) == 2
    assert 'ray://host:port' in capsys.readouterr().err


def test_tiny_dataset_and_fit_end_to_end(tmp_path):
    """The command line makes data and a model whose training loss decreases."""
    pytest.importorskip('torch')
    data = tmp_path / 'data'
    assert train_main(['dataset', str(data), '--samples', '200', '--chunk-size', '100',
                       '--workers', '2', '--k-max', '64', '--quiet']) == 0
    model_path = tmp_path / 'model.npz'
    assert train_main(['fit', str(model_path), '--data', str(data), '--hidden', '16,16,16',
                       '--max-epochs', '20', '--batch-size', '32', '--quiet']) == 0
    model = load_model(model_path)
    assert model.hidden_sizes == (16, 16, 16)
    card = (tmp_path / 'model.json').read_text()
    assert '"validation"' in card and (tmp_path / 'model.md').exists()
    report = json.loads(card)
    history = report['history']
    assert history[-1]['train_loss'] < history[0]['train_loss']
    assert report['dataset']['samples'] == 200
    estimate = TourEstimator(np.random.default_rng(0).normal(size=(10, 2)), model)
    assert np.isfinite(estimate.tour_estimate(np.arange(10)))


def test_train_command_reports_bad_arguments(tmp_path, capsys):
    """Bad arguments exit with status 2 and a message, not a traceback."""
    assert train_main(['fit', str(tmp_path / 'm.npz'), '--data', str(tmp_path)]) == 2
    assert 'not a dataset' in capsys.readouterr().err
    assert train_main(['dataset', str(tmp_path / 'd'), '--samples', '-5']) == 2
    assert 'samples' in capsys.readouterr().err
    with pytest.raises(SystemExit) as exit_info:
        train_main(['fit', 'm.npz', '--data', 'x', '--hidden', '0,4'])
    assert exit_info.value.code == 2
