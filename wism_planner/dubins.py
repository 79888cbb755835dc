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
Shortest Dubins maneuvers between two configurations (x, y, heading).

A configuration is (x, y, theta): position in metres and heading in radians,
counter-clockwise from the x-axis.  The shortest forward path with a minimum
turning radius is one of the six words LSL, LSR, RSL, RSR, RLR, LRL (Dubins, 1957),
each solved in closed form.  Lengths are in metres.
"""

from dataclasses import dataclass
import math

import numba as nb
import numpy as np

from .validation import check_positive_number

TWO_PI = 2.0 * math.pi

#: Word codes, in the order the kernels return them.
WORDS = ('LSL', 'LSR', 'RSL', 'RSR', 'RLR', 'LRL')

# Segment turning direction per word: +1 left, 0 straight, -1 right.
_WORD_STEERING = np.array(
    [[1, 0, 1], [1, 0, -1], [-1, 0, 1], [-1, 0, -1], [-1, 1, -1], [1, -1, 1]],
    dtype=np.int64,
)

# A turn this close to a full circle is rounding noise of a turn of zero
# (the goal lies on the turning circle): a shortest path never turns 2*pi.
_LOOP_EPS = 1e-9


def _in_batch_kernel(expr, caller_info, callee_info) -> bool:
    """
    Numba's inline cost model for the formula set: inline only into the batch kernel.

    LLVM vectorises the batch kernel's loop only when no call is left in its body;
    everywhere else a plain call compiles in a fraction of the time.
    """
    return caller_info.func_id.func_name == 'dubins_lengths_kernel'


@nb.njit(cache=True, nogil=True, error_model='numpy', inline=_in_batch_kernel)
def _mod2pi(x):
    y = x - TWO_PI * np.floor(x / TWO_PI)
    return 0.0 if y > TWO_PI - _LOOP_EPS else y


@nb.njit(cache=True, nogil=True, error_model='numpy')
def _wrap_pi(x):
    """Return the angle ``x`` wrapped to [-pi, pi) (the ROS yaw convention)."""
    if -math.pi <= x < math.pi:
        return x
    y = x - TWO_PI * np.floor((x + math.pi) / TWO_PI)
    # Rounding can land an ulp outside the range: that is -pi.
    if y < -math.pi or y >= math.pi:
        return -math.pi
    return y


# Polynomial kernels for atan2 and sin/cos, accurate to a few ulp: libm's calls cost
# 12-20 ns each and dominated the maneuver; these inline and overlap.  Least-squares
# fits in 40-digit arithmetic on the reduced ranges (atan: |z| <= tan(pi/12); sin, cos:
# |r| <= pi/4), weighted by relative error.
_ATAN = (1.0, -0.3333333333332989, 0.19999999998717238, -0.14285714101467445,
         0.11111097823847105, -0.09090368939725148, 0.07679332478434553,
         -0.06482883399541574, 0.044378725678378673)
_SIN = (1.0, -0.16666666666666666, 0.008333333333333321, -0.00019841269841253104,
        2.755731921338889e-06, -2.505210473797059e-08, 1.6058347588872334e-10,
        -7.577866317713777e-13)
_COS = (1.0, -0.5, 0.04166666666666643, -0.0013888888888858955, 2.48015872828965e-05,
        -2.755731286500346e-07, 2.0875555065189322e-09, -1.1352119523387582e-11)
_TAN_PI_12 = 0.2679491924311227
_SQRT3 = 1.7320508075688772
# pi/2 split so that k * _PIO2_HI is exact for |k| < 2**20 (Cody-Waite reduction).
_PIO2_HI = 1.57079632673412561417e+00
_PIO2_LO = 6.07710050650619224932e-11


@nb.njit(cache=True, nogil=True, error_model='numpy', inline=_in_batch_kernel)
def _atan2(y, x):
    # Written with selects only: on random headings every branch here would mispredict.
    ax = abs(x)
    ay = abs(y)
    mx = max(ax, ay)
    mn = min(ax, ay)
    reduce = mn > mx * _TAN_PI_12
    # atan(a) = pi/6 + atan((a*sqrt(3) - 1) / (a + sqrt(3))) on the upper range.
    num = mn * _SQRT3 - mx if reduce else mn
    den = mn + mx * _SQRT3 if reduce else mx
    den = den if den > 0.0 else 1.0
    z = num / den
    u = z * z
    u2 = u * u
    u4 = u2 * u2
    c = _ATAN
    poly = ((c[0] + c[1] * u) + (c[2] + c[3] * u) * u2
            + ((c[4] + c[5] * u) + (c[6] + c[7] * u) * u2) * u4 + c[8] * u4 * u4)
    r = z * poly + (math.pi / 6.0 if reduce else 0.0)
    r = 0.5 * math.pi - r if ay > ax else r
    r = math.pi - r if x < 0.0 else r
    return -r if y < 0.0 else r


@nb.njit(cache=True, nogil=True, error_model='numpy', inline=_in_batch_kernel)
def _acos(c):
    # (1 - c)(1 + c) keeps precision near |c| = 1; clamped to the domain.
    c = min(max(c, -1.0), 1.0)
    return _atan2(math.sqrt((1.0 - c) * (1.0 + c)), c)


@nb.njit(cache=True, nogil=True, error_model='numpy', inline=_in_batch_kernel)
def _sincos(x):
    k = np.floor(x * (2.0 / math.pi) + 0.5)
    r = (x - k * _PIO2_HI) - k * _PIO2_LO
    u = r * r
    u2 = u * u
    u4 = u2 * u2
    a = _SIN
    b = _COS
    s = r * ((a[0] + a[1] * u) + (a[2] + a[3] * u) * u2
             + ((a[4] + a[5] * u) + (a[6] + a[7] * u) * u2) * u4)
    c = ((b[0] + b[1] * u) + (b[2] + b[3] * u) * u2
         + ((b[4] + b[5] * u) + (b[6] + b[7] * u) * u2) * u4)
    quadrant = int(k) & 3
    odd = (quadrant & 1) != 0
    s1 = c if odd else s
    c1 = -s if odd else c
    flip = (quadrant & 2) != 0
    return (-s1 if flip else s1), (-c1 if flip else c1)


@nb.njit(cache=True, nogil=True, error_model='numpy', inline=_in_batch_kernel)
def _words(alpha, beta, d):
    """
    Segment lengths (t, p, q) of the six words for unit radius, in the order of WORDS.

    ``alpha`` and ``beta`` are the start and end headings relative to the chord, ``d``
    the chord length divided by the radius.  A word that does not exist has t = inf.
    Every word is evaluated, without branches (selects only), so loops over many
    configurations vectorise.  The one formula set of the module.
    """
    # With coincident points the chord direction is arbitrary: measure from the start
    # heading, or the atan2(0, 0) direction below creates a phantom loop.
    beta = beta - alpha if d <= 0.0 else beta
    alpha = 0.0 if d <= 0.0 else alpha
    sa, ca = _sincos(alpha)
    sb, cb = _sincos(beta)
    cab = ca * cb + sa * sb  # cos(alpha - beta)
    dd = d * d
    # The squared straight segments add dd last to a difference that cancels exactly for
    # aligned headings, so chords below 1e-8 radii keep their length (2 + dd rounds it off).
    th_lsl = _atan2(cb - ca, d + sa - sb)
    th_rsr = _atan2(ca - cb, d - sa + sb)
    p2 = dd + (2.0 - 2.0 * cab) + 2.0 * d * (sa - sb)
    lsl_t = _mod2pi(th_lsl - alpha) if p2 >= 0.0 else np.inf
    lsl_p = math.sqrt(max(p2, 0.0))
    lsl_q = _mod2pi(beta - th_lsl)
    p2 = dd + (2.0 - 2.0 * cab) + 2.0 * d * (sb - sa)
    rsr_t = _mod2pi(alpha - th_rsr) if p2 >= 0.0 else np.inf
    rsr_p = math.sqrt(max(p2, 0.0))
    rsr_q = _mod2pi(th_rsr - beta)
    p2 = dd + (2.0 * cab - 2.0) + 2.0 * d * (sa + sb)
    lsr_p = math.sqrt(max(p2, 0.0))
    th = _atan2(-ca - cb, d + sa + sb) - _atan2(-2.0, lsr_p)
    lsr_t = _mod2pi(th - alpha) if p2 >= 0.0 else np.inf
    lsr_q = _mod2pi(th - beta)
    p2 = dd + (2.0 * cab - 2.0) - 2.0 * d * (sa + sb)
    rsl_p = math.sqrt(max(p2, 0.0))
    th = _atan2(ca + cb, d - sa - sb) - _atan2(2.0, rsl_p)
    rsl_t = _mod2pi(alpha - th) if p2 >= 0.0 else np.inf
    rsl_q = _mod2pi(beta - th)
    # CCC words (valid for d < 4 only); the middle arc is 2*pi - acos(c), in [pi, 2*pi]:
    # wrapping it would turn the full loop of c = 1 into a zero-length word.
    c = (6.0 - dd + 2.0 * cab + 2.0 * d * (sa - sb)) / 8.0
    rlr_p = TWO_PI - _acos(c)
    rlr_t = _mod2pi(alpha - th_rsr + 0.5 * rlr_p)
    rlr_q = _mod2pi(alpha - beta - rlr_t + rlr_p)
    rlr_t = rlr_t if abs(c) <= 1.0 else np.inf
    c = (6.0 - dd + 2.0 * cab + 2.0 * d * (sb - sa)) / 8.0
    lrl_p = TWO_PI - _acos(c)
    lrl_t = _mod2pi(-alpha + th_lsl + 0.5 * lrl_p)
    lrl_q = _mod2pi(beta - alpha - lrl_t + lrl_p)
    lrl_t = lrl_t if abs(c) <= 1.0 else np.inf
    return (lsl_t, lsl_p, lsl_q, lsr_t, lsr_p, lsr_q, rsl_t, rsl_p, rsl_q,
            rsr_t, rsr_p, rsr_q, rlr_t, rlr_p, rlr_q, lrl_t, lrl_p, lrl_q)


@nb.njit(cache=True, nogil=True, error_model='numpy', inline=_in_batch_kernel)
def _shortest(w):
    """Return the shortest word's length among the six of :func:`_words`."""
    best = w[0] + w[1] + w[2]
    for k in range(1, 6):
        best = min(best, w[3 * k] + w[3 * k + 1] + w[3 * k + 2])
    return best


@nb.njit(cache=True, nogil=True, error_model='numpy', inline=_in_batch_kernel)
def _normalized_length(alpha, beta, d):
    """Length of the shortest word for unit radius."""
    return _shortest(_words(alpha, beta, d))


# The order ties are broken in: LSL, RSR, LSR, RSL, RLR, LRL (indices into WORDS).
_TIE_ORDER = (0, 3, 1, 2, 4, 5)


@nb.njit(cache=True, nogil=True, error_model='numpy')
def _normalized_words(alpha, beta, d):
    """Return (length, word, t, p, q) of the shortest word for unit radius."""
    w = _words(alpha, beta, d)
    best = np.inf
    word = -1
    for k in _TIE_ORDER:
        length = w[3 * k] + w[3 * k + 1] + w[3 * k + 2]
        if length < best:
            best = length
            word = k
    return best, word, w[3 * word], w[3 * word + 1], w[3 * word + 2]


@nb.njit(cache=True, nogil=True, error_model='numpy')
def _relative(x1, y1, theta1, x2, y2, theta2, turning_radius):
    """Return (alpha, beta, d): headings relative to the chord and chord length / radius."""
    dx = x2 - x1
    dy = y2 - y1
    d = math.sqrt(dx * dx + dy * dy) / turning_radius
    phi = _atan2(dy, dx)
    return _mod2pi(theta1 - phi), _mod2pi(theta2 - phi), d


@nb.njit(cache=True, nogil=True, error_model='numpy')
def dubins_length_kernel(x1, y1, theta1, x2, y2, theta2, turning_radius):
    """Length of the shortest Dubins maneuver (scalar kernel for other kernels)."""
    alpha, beta, d = _relative(x1, y1, theta1, x2, y2, theta2, turning_radius)
    return _normalized_length(alpha, beta, d) * turning_radius


@nb.njit(cache=True, nogil=True, error_model='numpy')
def dubins_word_kernel(x1, y1, theta1, x2, y2, theta2, turning_radius):
    """Return (length, word, t, p, q) of the shortest maneuver; segment lengths in metres."""
    alpha, beta, d = _relative(x1, y1, theta1, x2, y2, theta2, turning_radius)
    length, word, t, p, q = _normalized_words(alpha, beta, d)
    r = turning_radius
    return length * r, word, t * r, p * r, q * r


@nb.njit(cache=True, nogil=True, error_model='numpy')
def dubins_lengths_kernel(x1, y1, theta1, x2, y2, theta2, turning_radius, out):
    """
    Fill ``out[i]`` with the length between configurations given as 1-D arrays.

    Contiguous 1-D inputs let LLVM vectorise the branch-free word evaluation
    (about 6x faster than the same loop over rows of an (N, 3) array).
    """
    for i in range(out.shape[0]):
        dx = x2[i] - x1[i]
        dy = y2[i] - y1[i]
        phi = _atan2(dy, dx)
        d = math.sqrt(dx * dx + dy * dy) / turning_radius
        out[i] = _normalized_length(theta1[i] - phi, theta2[i] - phi, d) * turning_radius


@nb.njit(cache=True, nogil=True, error_model='numpy')
def _advance(x, y, theta, steering, s, turning_radius):
    """Pose after driving ``s`` metres from (x, y, theta) with the given steering."""
    if steering == 0:
        return x + s * math.cos(theta), y + s * math.sin(theta), theta
    r = turning_radius
    dtheta = steering * s / r
    theta2 = theta + dtheta
    # Left turn: centre at (x - r sin, y + r cos); right turn mirrored (steering = -1).
    x2 = x + steering * r * (math.sin(theta2) - math.sin(theta))
    y2 = y - steering * r * (math.cos(theta2) - math.cos(theta))
    return x2, y2, theta2


@nb.njit(cache=True, nogil=True, error_model='numpy')
def _sample_maneuver(x1, y1, theta1, x2, y2, theta2, turning_radius, step, steering):
    length, word, t, p, q = dubins_word_kernel(x1, y1, theta1, x2, y2, theta2, turning_radius)
    segments = (t, p, q)
    n_inner = int(math.ceil(length / step - 1e-9)) if length > 0.0 else 0
    n_samples = max(n_inner, 1) + 1
    out = np.empty((n_samples, 3))
    # Poses at the start of each segment.
    sx = np.empty(3)
    sy = np.empty(3)
    sth = np.empty(3)
    x, y, th = x1, y1, theta1
    for k in range(3):
        sx[k] = x
        sy[k] = y
        sth[k] = th
        x, y, th = _advance(x, y, th, steering[word, k], segments[k], turning_radius)
    for i in range(n_samples - 1):
        s = i * step
        k = 0
        while k < 2 and s > segments[k]:
            s -= segments[k]
            k += 1
        px, py, pth = _advance(sx[k], sy[k], sth[k], steering[word, k], s, turning_radius)
        out[i, 0] = px
        out[i, 1] = py
        out[i, 2] = _wrap_pi(pth)
    out[0, 0] = x1
    out[0, 1] = y1
    out[0, 2] = _wrap_pi(theta1)
    out[n_samples - 1, 0] = x2
    out[n_samples - 1, 1] = y2
    out[n_samples - 1, 2] = _wrap_pi(theta2)
    return out


def _as_configurations(array, name):
    arr = np.asarray(array, dtype=np.float64)
    if arr.ndim != 2 or arr.shape[1] != 3:
        raise ValueError(f'{name} must have shape (N, 3) of (x, y, theta); got {arr.shape}')
    if not np.all(np.isfinite(arr)):
        bad = int(np.flatnonzero(~np.all(np.isfinite(arr), axis=1))[0])
        raise ValueError(f'{name} must be finite; row {bad} is {arr[bad].tolist()}')
    return np.ascontiguousarray(arr)


def _as_configuration(config, name):
    return _as_configurations(np.reshape(np.asarray(config, dtype=np.float64), (1, -1)), name)[0]


def check_turning_radius(turning_radius) -> float:
    """Return ``turning_radius`` as a float; ValueError unless positive and finite."""
    return check_positive_number(turning_radius, 'turning_radius')


@dataclass(frozen=True)
class DubinsManeuver:
    """The shortest maneuver: its word (e.g. 'LSR') and segment lengths in metres."""

    word: str
    segments: tuple
    length: float


def dubins_length(start, end, turning_radius: float = 1.0) -> float:
    """
    Return the length (m) of the shortest Dubins maneuver from ``start`` to ``end``.

    :param start: configuration (x, y, theta), metres and radians.
    :param end: configuration (x, y, theta).
    :param turning_radius: minimum turning radius in metres.
    :raises ValueError: on a non-finite configuration or radius.
    """
    a = _as_configuration(start, 'start')
    b = _as_configuration(end, 'end')
    r = check_turning_radius(turning_radius)
    return float(dubins_length_kernel(a[0], a[1], a[2], b[0], b[1], b[2], r))


def dubins_lengths(starts, ends, turning_radius: float = 1.0) -> np.ndarray:
    """
    Return the shortest maneuver lengths (m) between matching rows of two (N, 3) arrays.

    :raises ValueError: on mismatched shapes or non-finite values.
    """
    a = _as_configurations(starts, 'starts')
    b = _as_configurations(ends, 'ends')
    if a.shape != b.shape:
        raise ValueError(f'starts and ends must have the same shape; got {a.shape} and {b.shape}')
    r = check_turning_radius(turning_radius)
    out = np.empty(a.shape[0])
    columns = [np.ascontiguousarray(c) for c in (*a.T, *b.T)]
    dubins_lengths_kernel(*columns, r, out)
    return out


def dubins_maneuver(start, end, turning_radius: float = 1.0) -> DubinsManeuver:
    """Return the word and segment lengths (m) of the shortest maneuver."""
    a = _as_configuration(start, 'start')
    b = _as_configuration(end, 'end')
    r = check_turning_radius(turning_radius)
    length, word, t, p, q = dubins_word_kernel(a[0], a[1], a[2], b[0], b[1], b[2], r)
    return DubinsManeuver(WORDS[word], (float(t), float(p), float(q)), float(length))


def sample_maneuver(start, end, turning_radius: float, step: float) -> np.ndarray:
    """
    Return poses (x, y, theta) every ``step`` metres along the shortest maneuver.

    The first row is ``start`` and the last row is ``end`` (their positions exactly
    as given); the rows between are ``step`` metres apart along the path (the last gap
    is shorter).  Every heading is wrapped to [-pi, pi), the ROS convention.

    :raises ValueError: on non-finite input or a non-positive step.
    """
    a = _as_configuration(start, 'start')
    b = _as_configuration(end, 'end')
    r = check_turning_radius(turning_radius)
    step = float(step)
    if not (math.isfinite(step) and step > 0.0):
        raise ValueError(f'step must be a positive finite number; got {step!r}')
    return _sample_maneuver(a[0], a[1], a[2], b[0], b[1], b[2], r, step, _WORD_STEERING)
