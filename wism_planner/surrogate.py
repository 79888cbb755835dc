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
WiSM, the windowing surrogate model (section V-B of the paper): fast tour estimates.

A trained regression model predicts the open-DTP cost C̄ of a window of w + 1
consecutive locations; the tour estimate is C̃_w(Σ) = (1/w) Σ_i C̄(Σ_{w,i}) (eq. 9 in the
tex's numbering).
Inference is a numba forward pass over exported weights (no torch).  Window costs are
cached per instance in a fixed-size table keyed by the window's location indices in
its canonical orientation (a window and its reverse share a key and a cost).

Input features, all at unit turning radius (coordinates divided by ρ):

- ``'paper'``: the 2(w + 1) coordinates, relative to the window's centroid;
- ``'canonical'``: translated to the first point, rotated so the second lies on the
  positive x-axis and mirrored so the third has y >= 0; the 2w - 1 coordinates that
  are not fixed by that (x1, x2, y2, x3, y3 for w = 3);
- ``'invariant'``: the w leg lengths squashed to l / (l + 2) and the (cos, sin) of
  the w - 1 turning angles, mirrored so the first non-zero turn is to the left.

The target is the cost itself (``'cost'``, the paper's) or its excess over the
polyline length (``'residual'``, >= 0), which tends to a function of the turning
angles alone as windows spread out, so sparse instances extrapolate.
"""

from dataclasses import dataclass, field
import json
import math
from pathlib import Path
import zipfile

import numba as nb
import numpy as np

from .dtp import leg_heading_cost
from .dubins import check_turning_radius
from .validation import check_points, check_sequence
from .windows import (canonical_key, check_key_range, lookup, new_table,
                      window_key_kernel)

FEATURE_SETS = ('paper', 'canonical', 'invariant')
TARGETS = ('cost', 'residual')
MODEL_FORMAT = 'wism-mlp-1'
#: The model installed with the package, loaded by ``load_model()``.
DEFAULT_MODEL = Path(__file__).resolve().parent / 'models' / 'wism-w3.npz'
# Leg lengths l (turning radii) enter the 'invariant' features as l / (l + _SQUASH).
_SQUASH = 2.0
# Windows whose legs are all shorter than this (turning radii), below the training
# data's scales, are also costed by a feasible path on leg headings
# (dtp.leg_heading_cost): the model takes near-straight runs of such legs for loops
# (6.66 for four collinear points 0.003 apart, cost 0.009).  Measured at 1 s: the paper's
# n = 100, d = 1 unchanged (0.499); capping every window with a leg under 1 whose
# prediction exceeds its polyline by 1 gave 0.514 there (clusters at 0.01: -6 %).
_SMALL_WINDOW = 0.1


class ModelFileError(ValueError):
    """A model file is missing, unreadable or inconsistent."""


def feature_count(features: str, window_size: int) -> int:
    """Return the number of model inputs of a feature set for windows of ``window_size``."""
    if features == 'paper':
        return 2 * (window_size + 1)
    if features == 'canonical':
        return 2 * window_size - 1
    if features == 'invariant':
        return 3 * window_size - 2
    raise ValueError(f'features must be one of {FEATURE_SETS}; got {features!r}')


@nb.njit(cache=True, nogil=True, error_model='numpy')
def _window_features(pts, idx, kind, out):
    """Write the features of window ``pts[idx]`` into ``out``; return its polyline length."""
    m = idx.shape[0]
    w = m - 1
    polyline = 0.0
    for j in range(w):
        dx = pts[idx[j + 1], 0] - pts[idx[j], 0]
        dy = pts[idx[j + 1], 1] - pts[idx[j], 1]
        polyline += math.sqrt(dx * dx + dy * dy)
    if kind == 0:
        cx = 0.0
        cy = 0.0
        for j in range(m):
            cx += pts[idx[j], 0]
            cy += pts[idx[j], 1]
        cx /= m
        cy /= m
        for j in range(m):
            out[2 * j] = pts[idx[j], 0] - cx
            out[2 * j + 1] = pts[idx[j], 1] - cy
    elif kind == 1:
        x0 = pts[idx[0], 0]
        y0 = pts[idx[0], 1]
        dx = pts[idx[1], 0] - x0
        dy = pts[idx[1], 1] - y0
        d = math.sqrt(dx * dx + dy * dy)
        c = 1.0
        s = 0.0
        if d > 0.0:
            c = dx / d
            s = dy / d
        out[0] = d
        mirror = 1.0
        for j in range(2, m):
            px = pts[idx[j], 0] - x0
            py = pts[idx[j], 1] - y0
            rx = c * px + s * py
            ry = -s * px + c * py
            if j == 2 and ry < 0.0:
                mirror = -1.0
            out[2 * j - 3] = rx
            out[2 * j - 2] = mirror * ry
    else:
        mirror = 0.0
        prev_x = 0.0
        prev_y = 0.0
        prev_l = 0.0
        for j in range(w):
            dx = pts[idx[j + 1], 0] - pts[idx[j], 0]
            dy = pts[idx[j + 1], 1] - pts[idx[j], 1]
            length = math.sqrt(dx * dx + dy * dy)
            out[j] = length / (length + _SQUASH)
            if j > 0:
                cos_turn = 1.0
                sin_turn = 0.0
                if length > 0.0 and prev_l > 0.0:
                    cos_turn = (prev_x * dx + prev_y * dy) / (prev_l * length)
                    sin_turn = (prev_x * dy - prev_y * dx) / (prev_l * length)
                if mirror == 0.0 and sin_turn != 0.0:
                    mirror = 1.0 if sin_turn > 0.0 else -1.0
                out[w + 2 * (j - 1)] = cos_turn
                out[w + 2 * (j - 1) + 1] = sin_turn
            prev_x = dx
            prev_y = dy
            prev_l = length
        if mirror < 0.0:
            for j in range(w - 1):
                out[w + 2 * j + 1] = -out[w + 2 * j + 1]
    return polyline


@nb.njit(cache=True, nogil=True, error_model='numpy', fastmath=True)
def _mlp(x, weights, biases, h0, h1):
    """Forward pass of the ReLU MLP; ``weights[k]`` is (outputs, inputs)."""
    n_layers = len(weights)
    src = x
    for layer in range(n_layers):
        w = weights[layer]
        b = biases[layer]
        dst = h0 if layer % 2 == 0 else h1
        n_out, n_in = w.shape
        for j in range(n_out):
            acc = b[j]
            for i in range(n_in):
                acc += w[j, i] * src[i]
            if layer < n_layers - 1 and acc < 0.0:
                acc = 0.0
            dst[j] = acc
        src = dst
    return src[0]


@nb.njit(cache=True, nogil=True, error_model='numpy')
def _longest_leg(pts, idx):
    longest = 0.0
    for j in range(idx.shape[0] - 1):
        dx = pts[idx[j + 1], 0] - pts[idx[j], 0]
        dy = pts[idx[j + 1], 1] - pts[idx[j], 1]
        longest = max(longest, math.sqrt(dx * dx + dy * dy))
    return longest


@nb.njit(cache=True, nogil=True, error_model='numpy')
def _predict_window(pts, idx, model, work):
    """Predicted open-DTP cost (unit radius) of window ``pts[idx]``."""
    weights, biases, x_mean, x_std, y_scale, options = model
    features, h0, h1 = work[1], work[2], work[3]
    polyline = _window_features(pts, idx, options[1], features)
    for i in range(features.shape[0]):
        features[i] = (features[i] - x_mean[i]) / x_std[i]
    y = _mlp(features, weights, biases, h0, h1) * y_scale[1] + y_scale[0]
    if options[2] == 1:
        # The residual over the polyline is >= 0: Dubins paths are never shorter.
        y = polyline + max(y, 0.0)
    else:
        y = max(y, polyline)
    if _longest_leg(pts, idx) < _SMALL_WINDOW:
        # The open-DTP cost is at most that of any feasible path.
        # Rare (and allocating): a wider work tuple would slow every call that passes it.
        window = np.empty((idx.shape[0], 2))
        for j in range(idx.shape[0]):
            window[j, 0] = pts[idx[j], 0]
            window[j, 1] = pts[idx[j], 1]
        # bool(): a run-time flag; a literal False would make numba compile the whole
        # DTP chain below leg_heading_cost a second time (5 s of a cold start).
        y = min(y, leg_heading_cost(window, bool(False)))
    return y


@nb.njit(cache=True, nogil=True, error_model='numpy')
def window_cost(pts, sequence, start, model, cache, work):
    """
    Return the cached cost (unit radius) of the window of ``sequence`` at ``start``.

    ``model``, ``cache`` and ``work`` are the tuples of a :class:`TourEstimator`
    (``kernel_arguments()``), so EA kernels can call this directly.
    """
    keys, values, stats = cache
    key = window_key_kernel(sequence, start, work[0])
    slot, hit = lookup(keys, values, stats, key)
    if not hit:
        keys[slot] = key
        values[slot] = _predict_window(pts, work[0], model, work)
    return values[slot]


@nb.njit(cache=True, nogil=True, error_model='numpy')
def sequence_estimate(pts, sequence, model, cache, work):
    """C̃_w of one sequence at unit radius (eq. 9)."""
    keys, values, stats = cache
    idx = work[0]
    total = 0.0
    for i in range(sequence.shape[0]):
        # The hit path passes arrays only: calls with the model tuple are costly.
        key = window_key_kernel(sequence, i, idx)
        slot, hit = lookup(keys, values, stats, key)
        if not hit:
            keys[slot] = key
            values[slot] = _predict_window(pts, idx, model, work)
        total += values[slot]
    return total / (idx.shape[0] - 1)


@nb.njit(cache=True, nogil=True, error_model='numpy')
def inversion_estimate(pts, parent, estimate, i, j, child, model, cache, work):
    """
    C̃_w (eq. 9) of ``child``, ``parent`` with positions i..j (i < j) reversed.

    From the parent's ``estimate``: only the windows across the two cuts change (one
    inside the reversed stretch is the reverse of a parent's window, the same canonical
    key), so 2w windows are looked up instead of n.  Falls back to the whole sum for
    short tours or an unknown (non-finite) ``estimate``.
    """
    n = parent.shape[0]
    keys, values, stats = cache
    idx = work[0]
    w = idx.shape[0] - 1
    if n < 2 * (w + 1) or not math.isfinite(estimate):
        return sequence_estimate(pts, child, model, cache, work)
    delta = 0.0
    for cut in range(2):
        # Windows starting at i - w .. i - 1 hold the cut before i, those at j - w + 1 .. j
        # the cut after j; the second range skips starts the first has (also modulo n).
        low = i - w if cut == 0 else max(j - w + 1, i)
        high = i - 1 if cut == 0 else min(j, n + i - w - 1)
        for start in range(low, high + 1):
            for side in range(2):
                # Arrays only on the hit path, as in sequence_estimate.
                key = window_key_kernel(child if side == 0 else parent, start % n, idx)
                slot, hit = lookup(keys, values, stats, key)
                if not hit:
                    keys[slot] = key
                    values[slot] = _predict_window(pts, idx, model, work)
                delta += values[slot] if side == 0 else -values[slot]
    return estimate + delta / w


@nb.njit(cache=True, nogil=True, error_model='numpy')
def chain_cost(pts, chain, length, n, model, cache, work):
    """
    Return the summed cost (unit radius) of the windows inside ``chain[:length]``.

    ``chain`` lists consecutive targets of some tour over ``n`` targets (not closed):
    the windows starting at 0 .. length - w - 1.  Local searches compare the chains
    around a move before and after it; the arguments are as for :func:`window_cost`.
    """
    keys, values, stats = cache
    idx = work[0]
    m = idx.shape[0]
    total = 0.0
    for start in range(length - m + 1):
        for j in range(m):
            idx[j] = chain[start + j]
        key = canonical_key(idx, n)
        slot, hit = lookup(keys, values, stats, key)
        if not hit:
            keys[slot] = key
            values[slot] = _predict_window(pts, idx, model, work)
        total += values[slot]
    return total


@nb.njit(cache=True, nogil=True, error_model='numpy')
def _population_estimates(pts, population, model, cache, work, out):
    for p in range(population.shape[0]):
        out[p] = sequence_estimate(pts, population[p], model, cache, work)


@nb.njit(cache=True, nogil=True, error_model='numpy')
def _predict_windows(windows_xy, model, work, out):
    m = windows_xy.shape[1]
    idx = np.arange(m)
    for b in range(windows_xy.shape[0]):
        out[b] = _predict_window(windows_xy[b], idx, model, work)


@nb.njit(cache=True, nogil=True, error_model='numpy')
def _features_batch(windows_xy, kind, out, polyline):
    idx = np.arange(windows_xy.shape[1])
    for b in range(windows_xy.shape[0]):
        polyline[b] = _window_features(windows_xy[b], idx, kind, out[b])


def window_features(windows_xy, features: str) -> tuple[np.ndarray, np.ndarray]:
    """Return (model inputs (m, F), polyline lengths (m,)) of (m, w + 1, 2) windows."""
    windows_xy = np.ascontiguousarray(windows_xy, dtype=np.float64)
    if windows_xy.ndim != 3 or windows_xy.shape[2] != 2 or windows_xy.shape[1] < 2:
        raise ValueError(f'windows must have shape (m, w + 1, 2); got {windows_xy.shape}')
    count = feature_count(features, windows_xy.shape[1] - 1)
    out = np.empty((windows_xy.shape[0], count))
    polyline = np.empty(windows_xy.shape[0])
    _features_batch(windows_xy, FEATURE_SETS.index(features), out, polyline)
    return out, polyline


@dataclass(frozen=True, eq=False)
class SurrogateModel:
    """
    A trained window-cost regressor: ReLU MLP weights, input/target scaling, metadata.

    ``weights[i]`` has shape (outputs, inputs) and ``biases[i]`` (outputs,), as in
    ``torch.nn.Linear``; the last layer has one output and no activation.
    """

    weights: tuple
    biases: tuple
    x_mean: np.ndarray
    x_std: np.ndarray
    y_mean: float
    y_std: float
    features: str = 'invariant'
    target: str = 'residual'
    window_size: int = 3
    metadata: dict = field(default_factory=dict)

    def __post_init__(self):
        _check_model(self)
        options = np.array([self.window_size, FEATURE_SETS.index(self.features),
                            TARGETS.index(self.target)], dtype=np.int64)
        # Single precision: twice the SIMD width, and the model is no more exact than that.
        kernel_model = (tuple(np.ascontiguousarray(w, dtype=np.float32) for w in self.weights),
                        tuple(np.ascontiguousarray(b, dtype=np.float32) for b in self.biases),
                        np.asarray(self.x_mean, dtype=np.float64),
                        np.asarray(self.x_std, dtype=np.float64),
                        np.array([self.y_mean, self.y_std], dtype=np.float64), options)
        object.__setattr__(self, '_kernel_model', kernel_model)

    @property
    def hidden_sizes(self) -> tuple:
        """Widths of the hidden layers."""
        return tuple(int(w.shape[0]) for w in self.weights[:-1])

    @property
    def parameter_count(self) -> int:
        """Count the weights and biases."""
        return int(sum(w.size + b.size for w, b in zip(self.weights, self.biases)))

    def kernel_model(self) -> tuple:
        """Return the model as the tuple of arrays the numba kernels take."""
        return self._kernel_model

    def new_work(self) -> tuple:
        """Scratch buffers for one thread of kernel calls."""
        width = max(w.shape[0] for w in self.weights)
        return (np.zeros(self.window_size + 1, dtype=np.int64),
                np.zeros(feature_count(self.features, self.window_size), np.float32),
                np.zeros(width, np.float32), np.zeros(width, np.float32))

    def predict(self, windows_xy) -> np.ndarray:
        """
        Predicted open-DTP costs of windows given as a (m, w + 1, 2) array, unit radius.

        The prediction depends on the window's direction; tour estimates use the
        canonical one, so a window and its reverse get the same cost there.
        """
        windows_xy = np.ascontiguousarray(windows_xy, dtype=np.float64)
        if windows_xy.ndim != 3 or windows_xy.shape[1:] != (self.window_size + 1, 2):
            raise ValueError(f'windows must have shape (m, {self.window_size + 1}, 2); got '
                             f'{windows_xy.shape}')
        out = np.empty(windows_xy.shape[0])
        _predict_windows(windows_xy, self._kernel_model, self.new_work(), out)
        return out

    def save(self, path) -> None:
        """Write the model as an ``.npz`` of plain arrays (loads without pickle)."""
        arrays = {'x_mean': np.asarray(self.x_mean), 'x_std': np.asarray(self.x_std)}
        for i, (w, b) in enumerate(zip(self.weights, self.biases)):
            arrays[f'weight_{i}'] = np.asarray(w)
            arrays[f'bias_{i}'] = np.asarray(b)
        header = {'format': MODEL_FORMAT, 'layers': len(self.weights),
                  'features': self.features, 'target': self.target,
                  'window_size': self.window_size, 'y_mean': self.y_mean,
                  'y_std': self.y_std, 'metadata': self.metadata}
        arrays['header'] = np.array(json.dumps(header))
        with open(path, 'wb') as stream:
            np.savez_compressed(stream, **arrays)


def _check_model(model):
    if model.features not in FEATURE_SETS:
        raise ModelFileError(f'unknown features {model.features!r}; expected one of '
                             f'{FEATURE_SETS}')
    if model.target not in TARGETS:
        raise ModelFileError(f'unknown target {model.target!r}; expected one of {TARGETS}')
    if isinstance(model.window_size, bool) or not isinstance(model.window_size, int) \
            or model.window_size < 1:
        raise ModelFileError(f'window_size must be a positive integer; got '
                             f'{model.window_size!r}')
    if len(model.weights) == 0 or len(model.weights) != len(model.biases):
        raise ModelFileError('the model needs as many bias vectors as weight matrices (>= 1)')
    count = feature_count(model.features, model.window_size)
    inputs = count
    for i, (w, b) in enumerate(zip(model.weights, model.biases)):
        if w.ndim != 2 or b.shape != (w.shape[0],) or w.shape[1] != inputs:
            raise ModelFileError(f'layer {i} has weight {w.shape} and bias {b.shape}; expected '
                                 f'({b.shape[0] if b.ndim == 1 else "?"}, {inputs}) and a '
                                 'matching bias')
        if not (np.all(np.isfinite(w)) and np.all(np.isfinite(b))):
            raise ModelFileError(f'layer {i} has non-finite parameters')
        inputs = w.shape[0]
    if inputs != 1:
        raise ModelFileError(f'the last layer must have one output; it has {inputs}')
    for name in ('x_mean', 'x_std'):
        value = np.asarray(getattr(model, name))
        if value.shape != (count,) or not np.all(np.isfinite(value)):
            raise ModelFileError(f'{name} must hold {count} finite numbers')
    if not np.all(np.asarray(model.x_std) > 0.0):
        raise ModelFileError('x_std must be positive')
    if not (math.isfinite(model.y_mean) and math.isfinite(model.y_std) and model.y_std > 0.0):
        raise ModelFileError('y_mean must be finite and y_std finite and positive')


def load_model(path=None) -> SurrogateModel:
    """
    Load a model written by :meth:`SurrogateModel.save`; None loads the shipped one.

    :raises ModelFileError: if the file is missing, not a model or inconsistent.
    """
    path = DEFAULT_MODEL if path is None else Path(path)
    if not path.exists():
        raise ModelFileError(f'model file {path} does not exist')
    if path.is_dir():
        raise ModelFileError(f'model file {path} is a folder, not an .npz file')
    try:
        if not zipfile.is_zipfile(path):
            raise ModelFileError(f'{path} is not a model file: it is not an .npz archive '
                                 '(what wism-train fit writes)')
        with np.load(path, allow_pickle=False) as data:
            arrays = {name: data[name] for name in data.files}
    except FileNotFoundError:
        raise ModelFileError(f'model file {path} does not exist') from None
    except (OSError, ValueError, zipfile.BadZipFile) as error:
        if isinstance(error, ModelFileError):
            raise
        raise ModelFileError(f'{path} is a damaged .npz archive ({type(error).__name__}: '
                             f'{error})') from None
    try:
        header = json.loads(str(arrays['header']))
        if header.get('format') != MODEL_FORMAT:
            raise ModelFileError(f'{path} has format {header.get("format")!r}; expected '
                                 f'{MODEL_FORMAT!r}')
        layers = int(header['layers'])
        return SurrogateModel(
            weights=tuple(arrays[f'weight_{i}'] for i in range(layers)),
            biases=tuple(arrays[f'bias_{i}'] for i in range(layers)),
            x_mean=arrays['x_mean'], x_std=arrays['x_std'],
            y_mean=float(header['y_mean']), y_std=float(header['y_std']),
            features=header['features'], target=header['target'],
            window_size=int(header['window_size']), metadata=header.get('metadata', {}))
    except ModelFileError as error:
        raise ModelFileError(f'{path}: {error}') from None
    except (KeyError, TypeError, ValueError) as error:
        raise ModelFileError(f'{path} is not a valid model file: missing or bad entry '
                             f'{error}') from None


class TourEstimator:
    """
    Surrogate tour-cost estimates C̃_w (eq. 9) for sequences over one target set.

    :param points: (n, 2) target positions in metres, n >= 2.
    :param model: a :class:`SurrogateModel`; None loads the shipped model.
    :param turning_radius: minimum turning radius ρ in metres; coordinates are
        divided by it for the model and costs multiplied back.
    :param cache_size: slots of the window-cost table (rounded up to a power of two,
        at least 4; 16 bytes each).  Slots come in pairs chosen by a hash of the key;
        a new window evicts the less recently used entry of its pair.
    """

    def __init__(self, points, model: SurrogateModel | None = None,
                 turning_radius: float = 1.0, cache_size: int = 1 << 20):
        pts = check_points(points)
        if len(pts) < 2:
            raise ValueError('points must hold at least 2 locations')
        self.turning_radius = check_turning_radius(turning_radius)
        self.model = load_model() if model is None else model
        if not isinstance(self.model, SurrogateModel):
            raise TypeError(f'model must be a SurrogateModel or None; got {type(model)}')
        check_key_range(len(pts), self.model.window_size)
        self.points = pts
        self._unit_points = np.ascontiguousarray(pts / self.turning_radius)
        self._keys, self._values, self._stats = new_table(cache_size)
        self._work = self.model.new_work()

    @property
    def window_size(self) -> int:
        """Locations per window minus one (w)."""
        return self.model.window_size

    def kernel_arguments(self) -> tuple:
        """(unit-radius points, model tuple, cache tuple, work tuple) for numba kernels."""
        return (self._unit_points, self.model.kernel_model(),
                (self._keys, self._values, self._stats), self._work)

    def tour_estimate(self, sequence) -> float:
        """Return C̃_w(sequence) in metres."""
        seq = check_sequence(sequence, len(self.points))
        pts, model, cache, work = self.kernel_arguments()
        return float(sequence_estimate(pts, seq, model, cache, work)) * self.turning_radius

    def population_estimates(self, population) -> np.ndarray:
        """Return C̃_w of every row of a (P, n) integer array of sequences, in metres."""
        pop = np.asarray(population)
        n = len(self.points)
        if pop.ndim != 2 or pop.shape[1] != n:
            raise ValueError(f'population must be a (P, {n}) array; got shape {pop.shape}')
        if pop.dtype.kind not in 'iu' or (len(pop) and not np.array_equal(
                np.sort(pop, axis=1), np.broadcast_to(np.arange(n), pop.shape))):
            raise ValueError(f'every row of population must be a permutation of range({n})')
        pop = pop.astype(np.int64, copy=False)
        out = np.empty(len(pop))
        pts, model, cache, work = self.kernel_arguments()
        _population_estimates(pts, np.ascontiguousarray(pop), model, cache, work, out)
        return out * self.turning_radius

    def window_costs(self, sequence) -> np.ndarray:
        """Return the predicted open-DTP cost of each window of ``sequence``, in metres."""
        seq = check_sequence(sequence, len(self.points))
        pts, model, cache, work = self.kernel_arguments()
        return np.array([window_cost(pts, seq, i, model, cache, work)
                         for i in range(len(seq))]) * self.turning_radius

    @property
    def cache_info(self) -> dict:
        """Hits, misses, capacity and filled slots of the window-cost table."""
        return {'hits': int(self._stats[0]), 'misses': int(self._stats[1]),
                'capacity': len(self._keys), 'filled': int(np.count_nonzero(self._keys >= 0))}

    def clear_cache(self) -> None:
        """Forget every cached window cost and reset the counters."""
        self._keys[:] = -1
        self._stats[:2] = 0
