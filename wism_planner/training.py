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
Training the windowing surrogate: labelled windows and the regression fit.

A sample is a window of w + 1 points at unit turning radius, labelled with its
open-DTP cost (the length of the best open tour through the points in order, with
free headings) found by open IRIS, and that solution's lower bound.  Datasets are
folders of chunk files plus ``dataset.json``; an interrupted generation resumes
where it stopped and gives the same samples as an uninterrupted one.  Fitting needs
PyTorch; nothing else in the package does.
"""

import dataclasses
import json
import math
import os
from pathlib import Path
import sys
import time

import numpy as np

from .cluster import check_ray_address, import_ray, run_tasks
from .dtp import IrisParameters
from .progress import ProgressBar
from .surrogate import FEATURE_SETS, SurrogateModel, TARGETS, window_features
from .validation import check_integer, check_points
from .windows import open_costs

#: Window point distributions: 'normal' is the paper's (coordinates i.i.d. N(0, 1));
#: 'log-scale' draws each window's standard deviation log-uniformly in [0.1, 10], so
#: windows as dense and as sparse as the paper's instances (d = 10 .. 0.1) are seen.
DISTRIBUTIONS = ('normal', 'log-scale')
_LOG_SCALE_RANGE = (0.1, 10.0)
_META_FILE = 'dataset.json'
# Training labels: open IRIS to a 1 % gap (the labels' own lower bounds are kept).
LABEL_IRIS = IrisParameters(k_max=1024, gap_tolerance=1e-2)
_DATASET_KEYS = ('samples', 'chunk_size', 'seed', 'distribution', 'window_size', 'k_max',
                 'gap_tolerance')


def sample_windows(rng: np.random.Generator, count: int, distribution: str = 'normal',
                   window_size: int = 3) -> np.ndarray:
    """Draw ``count`` windows of ``window_size`` + 1 points: a (count, w + 1, 2) array."""
    if distribution not in DISTRIBUTIONS:
        raise ValueError(f'distribution must be one of {DISTRIBUTIONS}; got {distribution!r}')
    points = rng.standard_normal((count, window_size + 1, 2))
    if distribution == 'log-scale':
        low, high = np.log(_LOG_SCALE_RANGE)
        points *= np.exp(rng.uniform(low, high, size=(count, 1, 1)))
    return points


def label_windows(windows_xy, k_max: int = LABEL_IRIS.k_max,
                  gap_tolerance: float = LABEL_IRIS.gap_tolerance
                  ) -> tuple[np.ndarray, np.ndarray]:
    """Return (open-DTP cost, lower bound) of each window (unit turning radius), by IRIS."""
    windows_xy = np.ascontiguousarray(windows_xy, dtype=np.float64)
    if windows_xy.ndim != 3 or windows_xy.shape[2] != 2:
        raise ValueError(f'windows_xy must be a (count, m, 2) array; got shape '
                         f'{windows_xy.shape}')
    if windows_xy.size:
        check_points(windows_xy.reshape(-1, 2), 'windows_xy')
    iris = IrisParameters(k_max=k_max, gap_tolerance=gap_tolerance)
    out = np.empty(len(windows_xy), dtype=np.complex128)
    open_costs(windows_xy, int(iris.k_max), float(iris.gap_tolerance), out)
    return out.real.copy(), out.imag.copy()


def _chunk_path(folder, index):
    return Path(folder) / f'chunk-{index:05d}.npz'


def _label_chunk(index, count, settings):
    """Draw and label chunk ``index``; return (points, cost, lower bound, seconds)."""
    t0 = time.perf_counter()
    _injected_failure(index)
    rng = np.random.default_rng([settings['seed'], index])
    points = sample_windows(rng, count, settings['distribution'], settings['window_size'])
    cost, lower_bound = label_windows(points, settings['k_max'], settings['gap_tolerance'])
    return points, cost, lower_bound, time.perf_counter() - t0


def _injected_failure(index):
    """
    Fail chunk ``index`` as the tests ask, in the JSON file ``WISM_TEST_FAILURES`` names.

    Its ``chunks`` lists chunk indices that raise; with ``marks`` naming a folder, each
    fails only on its first try (the try leaves a mark there), which is how tests see a
    retried task.  A file, not the variables themselves: the workers of a Ray instance
    started before a test see what the test asks.
    """
    path = os.environ.get('WISM_TEST_FAILURES')
    if not path:
        return
    try:
        request = json.loads(Path(path).read_text(encoding='utf-8'))
    except (OSError, ValueError):
        return
    if index not in request.get('chunks', ()):
        return
    marks = request.get('marks')
    if marks:
        mark = Path(marks) / f'chunk-{index}'
        if mark.exists():
            return
        mark.touch()
    raise RuntimeError(f'injected failure of chunk {index}')


def _write_chunk(folder, index, points, cost, lower_bound, seconds):
    path = _chunk_path(folder, index)
    partial = path.with_suffix('.partial.npz')
    np.savez(partial, points=points, cost=cost, lower_bound=lower_bound,
             seconds=np.float64(seconds))
    os.replace(partial, path)


class ChunkFailure(RuntimeError):
    """Chunks that could not be labelled; the others are on disk (rerun to resume)."""


def generate_dataset(folder, samples: int, *, seed: int = 0, distribution: str = 'normal',
                     window_size: int = 3, chunk_size: int = 2000, workers: int | None = None,
                     k_max: int = LABEL_IRIS.k_max,
                     gap_tolerance: float = LABEL_IRIS.gap_tolerance, progress: bool = True,
                     ray_address: str | None = None) -> dict:
    """
    Write ``samples`` labelled windows to ``folder`` (created), resuming an earlier run.

    Chunk i is drawn from the seed (``seed``, i), so the samples do not depend on the
    number of workers, on Ray or on interruptions; chunks already in ``folder`` are
    kept.  Chunks are labelled by ``workers`` local processes or, with ``ray_address``
    (``'local'``, ``'auto'`` or ``'ray://host:port'``), as Ray tasks (retried twice on
    failure); either way this process writes them as they arrive.  Returns the
    dataset's metadata.

    :raises ValueError: on invalid arguments, or if ``folder`` holds a dataset made
        with other settings.
    :raises ImportError: if ``ray_address`` is given and Ray is not installed.
    :raises ChunkFailure: if chunks failed (their indices; the rest are written).
    """
    labels = IrisParameters(k_max=k_max, gap_tolerance=gap_tolerance)
    settings = {
        'samples': check_integer(samples, 'samples'),
        'chunk_size': check_integer(chunk_size, 'chunk_size'),
        'seed': int(seed),
        'distribution': distribution,
        'window_size': check_integer(window_size, 'window_size'),
        'k_max': labels.k_max,
        'gap_tolerance': labels.gap_tolerance,
    }
    if distribution not in DISTRIBUTIONS:
        raise ValueError(f'distribution must be one of {DISTRIBUTIONS}; got {distribution!r}')
    workers = os.cpu_count() or 1 if workers is None else check_integer(workers, 'workers')
    if ray_address is not None:
        check_ray_address(ray_address)
        import_ray()
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    meta_path = folder / _META_FILE
    meta = {'turning_radius': 1.0, 'label_solver': 'open IRIS (wism_planner.windows.open_costs)',
            **settings, 'generation_seconds': 0.0}
    if meta_path.exists():
        old = json.loads(meta_path.read_text(encoding='utf-8'))
        differing = [k for k in _DATASET_KEYS if old.get(k) != settings[k]]
        if differing:
            raise ValueError(f'{folder} holds a dataset with other settings '
                             f'({", ".join(differing)} differ); use another folder')
        meta = old
    else:
        meta_path.write_text(json.dumps(meta, indent=1), encoding='utf-8')
    n_chunks = -(-settings['samples'] // settings['chunk_size'])
    sizes = [min(settings['chunk_size'], settings['samples'] - i * settings['chunk_size'])
             for i in range(n_chunks)]
    todo = [i for i in range(n_chunks) if not _chunk_path(folder, i).exists()]
    bar = ProgressBar(settings['samples'], 'labelling windows', 'samples', enabled=progress)
    bar.start_at(sum(sizes[i] for i in range(n_chunks) if i not in set(todo)))
    failed = {}
    tasks = [(i, sizes[i], settings) for i in todo]
    for position, outcome in run_tasks(_label_chunk, tasks, ray_address=ray_address,
                                       workers=workers):
        index = todo[position]
        if isinstance(outcome, BaseException):
            failed[index] = outcome
            continue
        _write_chunk(folder, index, *outcome)
        meta['generation_seconds'] += outcome[-1]
        meta_path.write_text(json.dumps(meta, indent=1), encoding='utf-8')
        bar.update(sizes[index])
    bar.close()
    if failed:
        first = min(failed)
        raise ChunkFailure(f'{len(failed)} of {n_chunks} chunks failed (indices '
                           f'{", ".join(map(str, sorted(failed)))}); the others are in '
                           f'{folder}, run again to resume.  Chunk {first}: '
                           f'{type(failed[first]).__name__}: {failed[first]}')
    return meta


def load_dataset(folder) -> dict:
    """
    Read a dataset folder: 'points' (m, w + 1, 2), 'cost', 'lower_bound' and 'meta'.

    :raises ValueError: if the folder is not a complete dataset.
    """
    folder = Path(folder)
    meta_path = folder / _META_FILE
    if not meta_path.exists():
        raise ValueError(f'{folder} is not a dataset: {_META_FILE} is missing')
    meta = json.loads(meta_path.read_text(encoding='utf-8'))
    n_chunks = -(-meta['samples'] // meta['chunk_size'])
    missing = [i for i in range(n_chunks) if not _chunk_path(folder, i).exists()]
    if missing:
        raise ValueError(f'{folder} is incomplete: {len(missing)} of {n_chunks} chunks are '
                         f'missing (run the generation again to finish it)')
    parts = [np.load(_chunk_path(folder, i)) for i in range(n_chunks)]
    return {
        'points': np.concatenate([p['points'] for p in parts]),
        'cost': np.concatenate([p['cost'] for p in parts]),
        'lower_bound': np.concatenate([p['lower_bound'] for p in parts]),
        'meta': meta,
    }


def _merge(datasets):
    if isinstance(datasets, dict):
        datasets = [datasets]
    if not datasets:
        raise ValueError('at least one dataset is needed')
    sizes = {d['points'].shape[1] for d in datasets}
    if len(sizes) != 1:
        raise ValueError(f'datasets mix window sizes {sorted(s - 1 for s in sizes)}')
    return (np.concatenate([d['points'] for d in datasets]),
            np.concatenate([d['cost'] for d in datasets]),
            [d.get('meta', {}) for d in datasets])


def _metrics(model, points, cost, polyline, train_cost_std):
    prediction = model.predict(points)
    error = prediction - cost
    own = (cost - polyline) if model.target == 'residual' else cost
    own_prediction = (prediction - polyline) if model.target == 'residual' else prediction
    return {
        'mse_standardized_target': float(np.mean(((own_prediction - own) / model.y_std) ** 2)),
        'mse_standardized_cost': float(np.mean((error / train_cost_std) ** 2)),
        'mean_relative_error': float(np.mean(np.abs(error) / np.maximum(cost, 1e-12))),
        'mean_absolute_error': float(np.mean(np.abs(error))),
        'samples': int(len(cost)),
    }


def fit_model(datasets, *, features: str = 'invariant', target: str = 'residual',
              hidden_sizes=(64, 64, 64), learning_rate: float = 1e-3, batch_size: int = 512,
              max_epochs: int = 500, patience: int = 10, validation_fraction: float = 0.2,
              seed: int = 0, threads: int | None = None, progress: bool = True,
              log=None) -> tuple:
    """
    Train a window-cost MLP with PyTorch (Adam, MSE on standardized targets).

    The samples are split at random into training and validation parts; training
    stops after ``patience`` epochs without a lower validation loss and keeps the
    best weights.  Returns (SurrogateModel, report) where the report holds the
    settings, timings and validation metrics of the returned model.

    :param datasets: one dataset (as from :func:`load_dataset`) or a list of them.
    :raises ValueError: on invalid arguments.
    :raises ImportError: if PyTorch is not installed.
    """
    try:
        import torch
    except ImportError:
        raise ImportError('fitting needs PyTorch: pip install torch') from None
    if features not in FEATURE_SETS:
        raise ValueError(f'features must be one of {FEATURE_SETS}; got {features!r}')
    if target not in TARGETS:
        raise ValueError(f'target must be one of {TARGETS}; got {target!r}')
    hidden_sizes = tuple(check_integer(h, 'hidden size') for h in hidden_sizes)
    batch_size = check_integer(batch_size, 'batch_size')
    max_epochs = check_integer(max_epochs, 'max_epochs')
    patience = check_integer(patience, 'patience')
    if not 0.0 < validation_fraction < 1.0:
        raise ValueError(f'validation_fraction must be in (0, 1); got {validation_fraction!r}')
    if not (learning_rate > 0.0 and math.isfinite(learning_rate)):
        raise ValueError(f'learning_rate must be positive; got {learning_rate!r}')
    log = log or (lambda line: print(line, file=sys.stderr, flush=True))
    points, cost, metas = _merge(datasets)
    if len(cost) < 10:
        raise ValueError(f'{len(cost)} samples are too few to train on')
    window_size = points.shape[1] - 1
    t0 = time.perf_counter()
    x, polyline = window_features(points, features)
    y = cost - polyline if target == 'residual' else cost.copy()
    rng = np.random.default_rng(seed)
    order = rng.permutation(len(y))
    n_val = max(1, int(round(validation_fraction * len(y))))
    val, train = order[:n_val], order[n_val:]
    x_mean = x[train].mean(axis=0)
    x_std = x[train].std(axis=0)
    x_std[x_std < 1e-12] = 1.0
    y_mean = float(y[train].mean())
    y_std = float(y[train].std()) or 1.0
    torch.manual_seed(seed)
    if threads is not None:
        torch.set_num_threads(check_integer(threads, 'threads'))
    xs = torch.from_numpy(((x - x_mean) / x_std).astype(np.float32))
    ys = torch.from_numpy(((y - y_mean) / y_std).astype(np.float32))
    x_train, y_train = xs[train], ys[train]
    x_val, y_val = xs[val], ys[val]
    sizes = (x.shape[1], *hidden_sizes, 1)
    layers = []
    for i in range(len(sizes) - 1):
        layers.append(torch.nn.Linear(sizes[i], sizes[i + 1]))
        if i < len(sizes) - 2:
            layers.append(torch.nn.ReLU())
    net = torch.nn.Sequential(*layers)
    optimiser = torch.optim.Adam(net.parameters(), lr=learning_rate, betas=(0.9, 0.999))
    loss_fn = torch.nn.MSELoss()
    generator = torch.Generator().manual_seed(seed)
    best_loss = math.inf
    best_state = None
    best_epoch = 0
    history = []
    for epoch in range(1, max_epochs + 1):
        t_epoch = time.perf_counter()
        net.train()
        permutation = torch.randperm(len(y_train), generator=generator)
        total = 0.0
        for start in range(0, len(y_train), batch_size):
            batch = permutation[start:start + batch_size]
            optimiser.zero_grad()
            loss = loss_fn(net(x_train[batch]).squeeze(1), y_train[batch])
            loss.backward()
            optimiser.step()
            total += float(loss.detach()) * len(batch)
        net.eval()
        with torch.no_grad():
            val_loss = float(loss_fn(net(x_val).squeeze(1), y_val))
        train_loss = total / len(y_train)
        history.append({'epoch': epoch, 'train_loss': train_loss, 'validation_loss': val_loss})
        improved = val_loss < best_loss
        if improved:
            best_loss, best_epoch = val_loss, epoch
            best_state = {k: v.detach().clone() for k, v in net.state_dict().items()}
        if progress:
            log(f'epoch {epoch:4d}  train {train_loss:.4e}  validation {val_loss:.4e}'
                f'{"  *" if improved else "   "}  best {best_loss:.4e} (epoch {best_epoch})  '
                f'{time.perf_counter() - t_epoch:.1f} s')
        if epoch - best_epoch >= patience:
            break
    net.load_state_dict(best_state)
    linear = [layer for layer in net if isinstance(layer, torch.nn.Linear)]
    model_weights = tuple(layer.weight.detach().numpy().astype(np.float32) for layer in linear)
    model_biases = tuple(layer.bias.detach().numpy().astype(np.float32) for layer in linear)
    training_seconds = time.perf_counter() - t0
    report = {
        'dataset': {
            'samples': int(len(y)),
            'window_size': window_size,
            'parts': metas,
            'generation_seconds': float(sum(m.get('generation_seconds', 0.0) for m in metas)),
        },
        'training': {
            'features': features, 'target': target, 'hidden_sizes': list(hidden_sizes),
            'activation': 'relu', 'optimiser': 'adam', 'learning_rate': learning_rate,
            'betas': [0.9, 0.999], 'loss': 'mse on standardized targets',
            'batch_size': batch_size, 'validation_fraction': validation_fraction,
            'patience': patience, 'max_epochs': max_epochs, 'epochs': len(history),
            'best_epoch': best_epoch, 'seed': seed, 'torch': torch.__version__,
            'threads': torch.get_num_threads(), 'seconds': training_seconds,
        },
        'history': history,
    }
    model = SurrogateModel(weights=model_weights, biases=model_biases,
                           x_mean=x_mean.astype(np.float32), x_std=x_std.astype(np.float32),
                           y_mean=y_mean, y_std=y_std, features=features, target=target,
                           window_size=window_size)
    report['validation'] = _metrics(model, points[val], cost[val], polyline[val],
                                    float(cost[train].std()))
    model = dataclasses.replace(model, metadata={k: v for k, v in report.items()
                                                 if k != 'history'})
    return model, report


def write_model_card(path, report: dict) -> None:
    """Write ``report`` as ``path`` (JSON) and the same path with ``.md`` (Markdown)."""
    path = Path(path)
    path.write_text(json.dumps(report, indent=1), encoding='utf-8')
    data, train, val = report['dataset'], report['training'], report['validation']
    parts = '\n'.join(
        f'  - {p.get("samples")} windows, distribution `{p.get("distribution")}`, seed '
        f'{p.get("seed")}, labels by {p.get("label_solver")} with k_max = {p.get("k_max")}, '
        f'gap tolerance {p.get("gap_tolerance")}; {p.get("generation_seconds", 0.0):.0f} s '
        'of worker time' for p in data['parts'])
    lines = [
        '# WiSM window-cost model',
        '',
        f'- Windows of w + 1 = {data["window_size"] + 1} points at unit turning radius, '
        f'{data["samples"]} samples in all:',
        parts,
        f'- MLP {train["hidden_sizes"]} ReLU, features `{train["features"]}`, target '
        f'`{train["target"]}`; Adam lr {train["learning_rate"]}, batch {train["batch_size"]}, '
        f'{train["epochs"]} epochs (best {train["best_epoch"]}, patience {train["patience"]}), '
        f'{train["seconds"]:.0f} s on {train["threads"]} threads (torch {train["torch"]}).',
        f'- Validation ({val["samples"]} samples, '
        f'{100 * train["validation_fraction"]:.0f} %): MSE on the standardized target '
        f'{val["mse_standardized_target"]:.3e}; MSE on the standardized cost '
        f'{val["mse_standardized_cost"]:.3e} (standardized over the mix of this data; '
        'benchmarks/surrogate.py gives the figure on N(0, 1) windows that compares with '
        'the 1.94e-2 of the paper); mean relative error '
        f'{100 * val["mean_relative_error"]:.2f} %; mean absolute error '
        f'{val["mean_absolute_error"]:.4f} turning radii.',
        '',
    ]
    path.with_suffix('.md').write_text('\n'.join(lines), encoding='utf-8')
