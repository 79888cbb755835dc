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

from .kernel_cache import interpreted, is_interpreting, runnable
from .validation import check_positive_number

TWO_PI = 2.0 * math.pi
_FMA = {'contract'}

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
# Rounding noise of the word formulas' unit-radius terms (the chord over the radius is
# below 4 wherever the noise matters).
_NOISE = 1e-14
# LRL exists up to 4 radii between the left circles' centres: up to rounding noise, else an
# LRL with a middle arc of pi (circles just touching) was lost to a longer word.
_CCC_REACH = 4.0 + _NOISE
# LSR exists from 2 radii between its circles' centres, p^2 = |a|^2 - 4 >= 0: down to
# rounding noise, else an LSR with no straight (circles just touching) was lost to a
# longer word.
_CSC_REACH = -4.0 * _NOISE


def _in_batch_kernel(expr, caller_info, callee_info) -> bool:
    """
    Numba's inline cost model for the formula set: inline only into the length kernels.

    LLVM vectorises a loop only when no call is left in its body: batch_lengths gets
    the words, dubins_lengths_kernel the relative frame.  dubins_length_kernel gets the
    relative frame too (its tuple, returned through memory, cost 3 ns a call), and
    shortest_length its words (a call to LRL cost 3 ns).  Everywhere else a plain call
    compiles in a fraction of the time (an inlined copy of the words costs about 4 s).
    """
    return caller_info.func_id.func_name in ('batch_lengths', 'dubins_lengths_kernel',
                                             'dubins_length_kernel', 'shortest_length')


@nb.njit(cache=True, nogil=True, error_model='numpy', fastmath=_FMA, inline=_in_batch_kernel)
def _snap(y):
    """``y`` in [0, 2*pi + eps], a turn: one within _LOOP_EPS of a full circle is zero."""
    return 0.0 if y > TWO_PI - _LOOP_EPS else y


@nb.njit(cache=True, nogil=True, error_model='numpy', fastmath=_FMA, inline=_in_batch_kernel)
def _mod2pi(x):
    # A multiply instead of a divide: rounding can put y an ulp below 0, which is 0.
    y = x - TWO_PI * np.floor(x * (1.0 / TWO_PI))
    return _snap(max(y, 0.0))


@nb.njit(cache=True, nogil=True, error_model='numpy', fastmath=_FMA, inline=_in_batch_kernel)
def _mod2pi_near(x):
    """:func:`_mod2pi` for ``x`` in [-2*pi, 4*pi): selects instead of a floor."""
    y = x + TWO_PI if x < 0.0 else x
    return _snap(y - TWO_PI if y >= TWO_PI else y)


@nb.njit(cache=True, nogil=True, error_model='numpy', fastmath=_FMA)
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
# |r| <= pi/4), weighted by relative error (sin to degree 13, its fit's error 1e-17).
_ATAN = (1.0, -0.3333333333332989, 0.19999999998717238, -0.14285714101467445,
         0.11111097823847105, -0.09090368939725148, 0.07679332478434553,
         -0.06482883399541574, 0.044378725678378673)
_SIN = (1.0, -0.16666666666666638, 0.008333333333324098, -0.0001984126983121267,
        2.7557314194305954e-06, -2.50508386574275e-08, 1.5901554148622334e-10)
_COS = (1.0, -0.5, 0.04166666666666643, -0.0013888888888858955, 2.48015872828965e-05,
        -2.755731286500346e-07, 2.0875555065189322e-09, -1.1352119523387582e-11)
_TAN_PI_12 = 0.2679491924311227
_SQRT3 = 1.7320508075688772
# pi/2 split so that k * _PIO2_HI is exact for |k| < 2**20 (Cody-Waite reduction).
_PIO2_HI = 1.57079632673412561417e+00
_PIO2_LO = 6.07710050650619224932e-11
# Adding and subtracting 1.5 * 2^52 rounds to the nearest integer (below 2^51 in
# magnitude): two additions instead of a floor and an addition.
_ROUND = 1.5 * 2.0 ** 52


@nb.njit(cache=True, nogil=True, error_model='numpy', fastmath=_FMA, inline='always')
def _atan_poly(u):
    """Return atan(z) / z for u = z^2, |z| <= tan(pi/12)."""
    u2 = u * u
    u4 = u2 * u2
    c = _ATAN
    return ((c[0] + c[1] * u) + (c[2] + c[3] * u) * u2
            + ((c[4] + c[5] * u) + (c[6] + c[7] * u) * u2) * u4 + c[8] * u4 * u4)


@nb.njit(cache=True, nogil=True, error_model='numpy', fastmath=_FMA, inline='always')
def _atan_reduced(num, den):
    """
    Return (upper, z) with atan(num / den) = (pi/6 if upper else 0) + atan(z), |z| <= tan(pi/12).

    For 0 <= num <= den.  Both quotients at once, the range test beside the divisions:
    atan(a) = pi/6 + atan((a*sqrt(3) - 1) / (a + sqrt(3))) on the upper range.
    """
    upper = num > den * _TAN_PI_12
    z = num / den
    z_upper = (num * _SQRT3 - den) / (num + den * _SQRT3)
    return upper, (z_upper if upper else z)


@nb.njit(cache=True, nogil=True, error_model='numpy', fastmath=_FMA, inline='always')
def _angle(y, x, full_turn):
    """Return atan2(y, x) in (-pi, pi], or in [0, 2*pi] when ``full_turn`` (a literal bool)."""
    # Written with selects only: on random headings every branch here would mispredict.
    ax = abs(x)
    ay = abs(y)
    mx = max(ax, ay)
    mn = min(ax, ay)
    reduce, z = _atan_reduced(mn, mx)
    z = z if mx > 0.0 else 0.0
    # The angle is offset +- atan(z), offset and sign from the octant: the selects run
    # beside the divisions and the polynomial, one FMA after them.
    steep = ay > ax
    behind = x < 0.0
    below = y < 0.0
    offset = math.pi / 6.0 if reduce else 0.0
    offset = 0.5 * math.pi - offset if steep else offset
    offset = math.pi - offset if behind else offset
    offset = ((TWO_PI if full_turn else 0.0) - offset) if below else offset
    # atan's argument changes sign with each of steep, behind and below (a product of
    # signs: a select on a boolean xor compiles to branches).
    sign = math.copysign(1.0, x) * math.copysign(1.0, y)
    sign = -sign if steep else sign
    return offset + (sign * z) * _atan_poly(z * z)


@nb.njit(cache=True, nogil=True, error_model='numpy', fastmath=_FMA, inline=_in_batch_kernel)
def _atan2(y, x):
    return _angle(y, x, False)


@nb.njit(cache=True, nogil=True, error_model='numpy', fastmath=_FMA, inline=_in_batch_kernel)
def _turn_angle(y, x):
    """Return the angle of (x, y) as a left turn in [0, 2*pi): _mod2pi_near(_atan2(y, x))."""
    return _snap(_angle(y, x, True))


@nb.njit(cache=True, nogil=True, error_model='numpy', fastmath=_FMA, inline=_in_batch_kernel)
def _reduced_sincos(x):
    """Return (sin r, cos r, quadrant) with x = r + quadrant * pi/2 (mod 2*pi), |r| <= pi/4."""
    k = (x * (2.0 / math.pi) + _ROUND) - _ROUND
    r = (x - k * _PIO2_HI) - k * _PIO2_LO
    u = r * r
    u2 = u * u
    u4 = u2 * u2
    a = _SIN
    b = _COS
    s = r * ((a[0] + a[1] * u) + (a[2] + a[3] * u) * u2
             + ((a[4] + a[5] * u) + a[6] * u2) * u4)
    c = ((b[0] + b[1] * u) + (b[2] + b[3] * u) * u2
         + ((b[4] + b[5] * u) + (b[6] + b[7] * u) * u2) * u4)
    return s, c, int(k) & 3


@nb.njit(cache=True, nogil=True, error_model='numpy', fastmath=_FMA, inline='always')
def _quarter_turns(x, y, quadrant):
    """Return (x, y) turned by ``quadrant`` quarter turns: i^quadrant (x + iy), by selects."""
    odd = (quadrant & 1) != 0
    x1 = -y if odd else x
    y1 = x if odd else y
    flip = (quadrant & 2) != 0
    return (-x1 if flip else x1), (-y1 if flip else y1)


@nb.njit(cache=True, nogil=True, error_model='numpy', fastmath=_FMA, inline=_in_batch_kernel)
def _sincos(x):
    s, c, quadrant = _reduced_sincos(x)
    c1, s1 = _quarter_turns(c, s, quadrant)
    return s1, c1


@nb.njit(cache=True, nogil=True, error_model='numpy', fastmath=_FMA, inline=_in_batch_kernel)
def _turn_to(ux, uy, vx, vy):
    """Left turn (rad, in [0, 2*pi)) from direction (ux, uy) to direction (vx, vy)."""
    return _turn_angle(ux * vy - uy * vx, ux * vx + uy * vy)


@nb.njit(cache=True, nogil=True, error_model='numpy', fastmath=_FMA, inline=_in_batch_kernel)
def _in_arc(ux, uy, wx, wy, sweep, vx, vy, slack):
    """
    Whether direction v lies on the left-turning arc of ``sweep`` rad from u to w.

    ``slack`` is |v| times the angle by which v may lie outside and still count.
    """
    after_u = ux * vy - uy * vx
    before_w = vx * wy - vy * wx
    # Up to a half-turn, v = -u passes both tests when w = u: v must face the bisector too.
    ahead = vx * (ux + wx) + vy * (uy + wy)
    # Past a half-turn either test suffices.  One comparison of a min and max (the
    # booleans' logic would pass through integer registers).
    within = min(min(after_u, before_w), ahead)
    within = max(within, max(after_u, before_w)) if sweep > math.pi else within
    return within >= -slack


# The word formulas take the start and end headings relative to the chord as sines and
# cosines (sa, ca, sb, cb), the left turn m from start to end heading (rad, [0, 2*pi)) and
# the chord over the radius d.  Only the left-turning words are written out: a
# right-turning word is its mirror image, the same formula at (-sa, ca, -sb, cb, m_right).


@nb.njit(cache=True, nogil=True, error_model='numpy', fastmath=_FMA, inline=_in_batch_kernel)
def _lsl(sa, ca, sb, cb, m, d):
    """LSL: (p, turn, vx, vy), the straight segment (vx, vy) of length p, arcs adding to turn."""
    vx = d + sa - sb
    vy = cb - ca
    p = math.sqrt(vx * vx + vy * vy)
    # The two left arcs add up to m, or to m + 2*pi when the straight segment's direction
    # is not on the way from the start heading to the end heading: no atan2 needed.  A
    # segment of rounding-noise length (coincident circles) has no direction: no loop.
    inside = _in_arc(ca, sa, cb, sb, m, vx, vy, _LOOP_EPS * p + _NOISE)
    return p, (m if inside else m + TWO_PI), vx, vy


@nb.njit(cache=True, nogil=True, error_model='numpy', fastmath=_FMA, inline=_in_batch_kernel)
def _lsr_straight(sa, ca, sb, cb, d):
    """
    Return LSR's straight segment (p2, p, wx, wy): squared length, direction.

    LSR exists where p2 >= _CSC_REACH; the direction (wx, wy) is relative to the start
    heading.
    """
    # (ax, ay) joins the left circle's centre to the right one's, |a|^2 = p^2 + 4; the
    # segment's direction is a turned by -atan2(-2, p), the product with p + 2i.  Turned
    # to the start heading's frame first, beside the square root: one product after it.
    ax = d + sa + sb
    ay = -ca - cb
    bx = ax * ca + ay * sa
    by = ay * ca - ax * sa
    p2 = ax * ax + ay * ay - 4.0
    p = math.sqrt(max(p2, 0.0))
    return p2, p, bx * p - 2.0 * by, by * p + 2.0 * bx


@nb.njit(cache=True, nogil=True, error_model='numpy', fastmath=_FMA, inline=_in_batch_kernel)
def _lsr_arcs(m, wx, wy):
    """Return the arcs (t, q) of LSR given its straight segment's relative direction."""
    t = _turn_angle(wy, wx)
    return t, _mod2pi_near(t - m)


@nb.njit(cache=True, nogil=True, error_model='numpy', fastmath=_FMA, inline=_in_batch_kernel)
def _lrl_middle(vx, vy, s):
    """Return the middle arc of LRL from LSL's straight segment: (sin h, cos h, 2*pi - 2h)."""
    # s = |v| joins the two left circles' centres (LRL exists for s <= 4); the middle arc
    # is 2*pi - acos(1 - s^2 / 8) = 2*pi - 2h with sin h = s / 4, in [pi, 2*pi].  cos h
    # from |v|^2: the square roots run side by side.
    sh = 0.25 * s
    ch = 0.25 * math.sqrt(max(16.0 - (vx * vx + vy * vy), 0.0))
    # h / 2 = atan(sh / (1 + ch)), an argument in [0, 1]: no octant to find.
    reduce, z = _atan_reduced(sh, 1.0 + ch)
    # 2*pi - 2h = 2*pi - 4 (pi/6 or 0 + atan(z)).
    base = (4.0 / 3.0) * math.pi if reduce else TWO_PI
    return sh, ch, base - 4.0 * z * _atan_poly(z * z)


@nb.njit(cache=True, nogil=True, error_model='numpy', fastmath=_FMA, inline=_in_batch_kernel)
def _lrl_length(sa, ca, sb, cb, m, vx, vy, s):
    """
    Return LRL's (length, p, ex, ey) from LSL's straight segment (vx, vy) of length s <= 4.

    p is the middle arc and (ex, ey) the direction, relative to the start heading and of
    length s, in which the first arc ends: the first arc is its left turn from (1, 0).
    """
    sh, ch, p = _lrl_middle(vx, vy, s)
    # The first arc ends at the angle of -v conj(u_alpha) exp(-ih).
    zx = ca * vx + sa * vy
    zy = ca * vy - sa * vx
    ex = -ch * zx - sh * zy
    ey = sh * zx - ch * zy
    # The outer arcs add up to r = m + p (mod 2*pi), or to r + 2*pi when the first one
    # ends past r (an arc test, as LSL's: no atan2).  r's direction is exp(i m) exp(-2ih).
    r = m + p - TWO_PI
    r = r + TWO_PI if r < 0.0 else r
    cm = ca * cb + sa * sb
    sm = ca * sb - sa * cb
    c2 = ch * ch - sh * sh
    s2 = 2.0 * sh * ch
    inside = _in_arc(1.0, 0.0, cm * c2 + sm * s2, sm * c2 - cm * s2, r, ex, ey,
                     _LOOP_EPS * s + _NOISE)
    return p + (r if inside else r + TWO_PI), p, ex, ey


@nb.njit(cache=True, nogil=True, error_model='numpy', fastmath=_FMA, inline=_in_batch_kernel)
def _first_arc(t, arcs):
    """Return a CSC or CCC word's first arc ``t`` (rad) agreeing with the arc test on ``arcs``."""
    # ``arcs`` is the sum of the outer arcs from the arc test.  It and the atan2 round
    # differently within its slack: a first arc just past the sum ends there, one just
    # short of a full turn is none.
    return min(t, arcs) if t <= 0.5 * (arcs + TWO_PI) else 0.0


@nb.njit(cache=True, nogil=True, error_model='numpy', fastmath=_FMA, inline=_in_batch_kernel)
def _words(sa, ca, sb, cb, m, d):
    """
    (length, t, p) of the six words for unit radius, in the order of WORDS.

    Arguments as for the word formulas above; a word that does not exist has length inf.
    Every word is evaluated, without branches (selects only), so loops over many
    configurations vectorise; the lengths alone need four atan2 calls.
    """
    m_right = _mod2pi_near(-m)
    lsl_p, lsl_turn, lx, ly = _lsl(sa, ca, sb, cb, m, d)
    rsr_p, rsr_turn, rx, ry = _lsl(-sa, ca, -sb, cb, m_right, d)
    lsl_t = _first_arc(_turn_to(ca, sa, lx, ly), lsl_turn)
    rsr_t = _first_arc(_turn_to(ca, -sa, rx, ry), rsr_turn)
    p2, lsr_p, vx, vy = _lsr_straight(sa, ca, sb, cb, d)
    lsr_t, lsr_q = _lsr_arcs(m, vx, vy)
    lsr = lsr_t + lsr_p + lsr_q if p2 >= _CSC_REACH else np.inf
    p2, rsl_p, vx, vy = _lsr_straight(-sa, ca, -sb, cb, d)
    rsl_t, rsl_q = _lsr_arcs(m_right, vx, vy)
    rsl = rsl_t + rsl_p + rsl_q if p2 >= _CSC_REACH else np.inf
    lrl, lrl_p, ex, ey = _lrl_length(sa, ca, sb, cb, m, lx, ly, lsl_p)
    lrl_t = _first_arc(_turn_angle(ey, ex), lrl - lrl_p)
    lrl = lrl if lsl_p <= _CCC_REACH else np.inf
    rlr, rlr_p, ex, ey = _lrl_length(-sa, ca, -sb, cb, m_right, rx, ry, rsr_p)
    rlr_t = _first_arc(_turn_angle(ey, ex), rlr - rlr_p)
    rlr = rlr if rsr_p <= _CCC_REACH else np.inf
    return (lsl_p + lsl_turn, lsl_t, lsl_p, lsr, lsr_t, lsr_p, rsl, rsl_t, rsl_p,
            rsr_p + rsr_turn, rsr_t, rsr_p, rlr, rlr_t, rlr_p, lrl, lrl_t, lrl_p)


@nb.njit(cache=True, nogil=True, error_model='numpy', fastmath=_FMA, inline=_in_batch_kernel)
def batch_length(sa, ca, sb, cb, m, d):
    """Length of the shortest word for unit radius, branch-free (for vectorised loops)."""
    w = _words(sa, ca, sb, cb, m, d)
    return min(min(w[0], w[3]), min(w[6], w[9]), min(w[12], w[15]))


@nb.njit(cache=True, nogil=True, error_model='numpy', fastmath=_FMA, inline='always')
def _ccc_length(sa, ca, sb, cb, m, vx, vy, s):
    """Return the length of LRL from LSL's straight segment, inf where LRL does not exist."""
    if s > _CCC_REACH:
        return np.inf
    return _lrl_length(sa, ca, sb, cb, m, vx, vy, s)[0]


@nb.njit(cache=True, nogil=True, error_model='numpy', fastmath=_FMA, inline='always')
def _mixed_lower(p2, p, wy, near, far):
    """Return a lower bound of LSR's length from its straight segment (inf: no LSR)."""
    # t - q = m (mod 2*pi) with t, q in [0, 2*pi): t + q >= min(m, 2*pi - m), and when the
    # segment turns more than a half-turn from the start heading (wy < 0), the max of both.
    # |w| = p^2 + 4: a turn short of a full one by rounding noise is snapped to none (near).
    half_turn = wy >= -2.0 * _LOOP_EPS * (p2 + 4.0)
    return p + (near if half_turn else far) if p2 >= _CSC_REACH else np.inf


@nb.njit(cache=True, nogil=True, error_model='numpy', fastmath=_FMA, inline='always')
def _mixed_length(m, p, wx, wy):
    """Return LSR's length from its straight segment (length p, relative direction w)."""
    t, q = _lsr_arcs(m, wx, wy)
    return t + p + q


@nb.njit(cache=True, nogil=True, error_model='numpy', fastmath=_FMA, inline='always')
def _mixed_lengths(sa, ca, sb, cb, m, m_right, d, best):
    """Return min(best, LSR, RSL), evaluating a word only when its lower bound beats best."""
    p2, p, wx, wy = _lsr_straight(sa, ca, sb, cb, d)
    p2_right, p_right, vx, vy = _lsr_straight(-sa, ca, -sb, cb, d)
    near = min(m, m_right) - 4.0 * _LOOP_EPS
    far = max(m, m_right) - 4.0 * _LOOP_EPS
    lower = _mixed_lower(p2, p, wy, near, far)
    lower_right = _mixed_lower(p2_right, p_right, vy, near, far)
    # The word of the smaller bound is evaluated without a branch (a test of the bounds
    # against best would mispredict on a third of random pairs, each costing the
    # dependency chain up to it), chosen by exact products with 1 and 0 (selects on one
    # condition become a branch).  Its length is at least its bound: the max is the
    # length, or inf when neither word exists.
    f = 1.0 if lower <= lower_right else 0.0
    g = 1.0 - f
    length = _mixed_length(f * m + g * m_right, f * p + g * p_right,
                           f * wx + g * vx, f * wy + g * vy)
    best = min(best, max(length, min(lower, lower_right)))
    # The other word beats it in 2.5 % of random pairs.
    if max(lower, lower_right) >= best:
        return best
    return min(best, _mixed_length(g * m + f * m_right, g * p + f * p_right,
                                   g * wx + f * vx, g * wy + f * vy))


@nb.njit(cache=True, nogil=True, error_model='numpy', fastmath=_FMA)
def shortest_length(sa, ca, sb, cb, m, d):
    """
    Length of the shortest word for unit radius, for scalar callers.

    The words of :func:`_words`, but of LSR and RSL only the one of the smaller lower
    bound is evaluated, the other where its bound beats the shortest so far (one atan2
    each), and LRL and RLR only where they exist (half an atan2 each, the middle arc).
    """
    m_right = _mod2pi_near(-m)
    lsl_p, lsl_turn, lx, ly = _lsl(sa, ca, sb, cb, m, d)
    rsr_p, rsr_turn, rx, ry = _lsl(-sa, ca, -sb, cb, m_right, d)
    best = min(lsl_p + lsl_turn, rsr_p + rsr_turn)
    best = _mixed_lengths(sa, ca, sb, cb, m, m_right, d, best)
    best = min(best, _ccc_length(sa, ca, sb, cb, m, lx, ly, lsl_p))
    return min(best, _ccc_length(-sa, ca, -sb, cb, m_right, rx, ry, rsr_p))


# The order ties are broken in: LSL, RSR, LSR, RSL, RLR, LRL (indices into WORDS).
_TIE_ORDER = (0, 3, 1, 2, 4, 5)


@nb.njit(cache=True, nogil=True, error_model='numpy', fastmath=_FMA)
def _normalized_words(sa, ca, sb, cb, m, d):
    """Return (length, word, t, p, q) of the shortest word for unit radius."""
    w = _words(sa, ca, sb, cb, m, d)
    best = np.inf
    word = -1
    for k in _TIE_ORDER:
        if w[3 * k] < best:
            best = w[3 * k]
            word = k
    t = w[3 * word + 1]
    p = w[3 * word + 2]
    return best, word, t, p, max(best - t - p, 0.0)


@nb.njit(cache=True, nogil=True, error_model='numpy', fastmath=_FMA, inline=_in_batch_kernel)
def chord_frame(dx, dy):
    """Return (ux, uy, chord): the unit chord direction ((1, 0) for a zero chord), its length."""
    chord = math.sqrt(dx * dx + dy * dy)
    scale = 1.0 / chord if chord > 0.0 else 0.0
    return (dx * scale if chord > 0.0 else 1.0), dy * scale, chord


@nb.njit(cache=True, nogil=True, error_model='numpy', fastmath=_FMA, inline=_in_batch_kernel)
def to_chord(s, c, ux, uy):
    """Return (sin, cos) of a heading given as (s, c), relative to the chord (ux, uy)."""
    return s * ux - c * uy, c * ux + s * uy


@nb.njit(cache=True, nogil=True, error_model='numpy', fastmath=_FMA, inline=_in_batch_kernel)
def relative_sincos(theta, ux, uy):
    """Return (sin, cos) of heading ``theta`` (rad) relative to the chord direction (ux, uy)."""
    s, c, quadrant = _reduced_sincos(theta)
    # exp(i theta) conj(u) = exp(i r) g with g = i^quadrant conj(u): g's selects run beside
    # the polynomials, one product after them.
    gx, gy = _quarter_turns(ux, -uy, quadrant)
    return s * gx + c * gy, c * gx - s * gy


@nb.njit(cache=True, nogil=True, error_model='numpy', fastmath=_FMA, inline=_in_batch_kernel)
def _relative(x1, y1, theta1, x2, y2, theta2, turning_radius):
    """Return the word formulas' arguments (sa, ca, sb, cb, m, d) for two configurations."""
    ux, uy, chord = chord_frame(x2 - x1, y2 - y1)
    sa, ca = relative_sincos(theta1, ux, uy)
    sb, cb = relative_sincos(theta2, ux, uy)
    return sa, ca, sb, cb, _mod2pi(theta2 - theta1), chord / turning_radius


@nb.njit(cache=True, nogil=True, error_model='numpy', fastmath=_FMA)
def dubins_length_kernel(x1, y1, theta1, x2, y2, theta2, turning_radius):
    """Length of the shortest Dubins maneuver (scalar kernel for other kernels)."""
    sa, ca, sb, cb, m, d = _relative(x1, y1, theta1, x2, y2, theta2, turning_radius)
    return shortest_length(sa, ca, sb, cb, m, d) * turning_radius


@nb.njit(cache=True, nogil=True, error_model='numpy', fastmath=_FMA)
def chord_length(ux, uy, d, s1, c1, theta1, s2, c2, theta2):
    """
    Unit-radius length from heading ``theta1`` to ``theta2`` across a chord.

    (ux, uy, d) is the chord's :func:`chord_frame` (d in turning radii) and s, c the
    headings' sines and cosines: for callers that keep them per leg and per heading,
    a length costs no square root, sine or cosine.
    """
    sa, ca = to_chord(s1, c1, ux, uy)
    sb, cb = to_chord(s2, c2, ux, uy)
    return shortest_length(sa, ca, sb, cb, _mod2pi(theta2 - theta1), d)


@nb.njit(cache=True, nogil=True, error_model='numpy', fastmath=_FMA)
def dubins_word_kernel(x1, y1, theta1, x2, y2, theta2, turning_radius):
    """Return (length, word, t, p, q) of the shortest maneuver; segment lengths in metres."""
    sa, ca, sb, cb, m, d = _relative(x1, y1, theta1, x2, y2, theta2, turning_radius)
    length, word, t, p, q = _normalized_words(sa, ca, sb, cb, m, d)
    r = turning_radius
    return length * r, word, t * r, p * r, q * r


@nb.njit(cache=True, nogil=True, error_model='numpy', fastmath=_FMA)
def batch_lengths(sa, ca, sb, cb, m, d, out):
    """
    Fill ``out[i]`` with the unit-radius length for the word formulas' arguments at i.

    The arguments are contiguous 1-D arrays: the branch-free words vectorise here (and
    only here, the one loop the formula set is inlined into).
    """
    for i in range(out.shape[0]):
        out[i] = batch_length(sa[i], ca[i], sb[i], cb[i], m[i], d[i])


# Pairs per block of dubins_lengths_kernel: its argument rows stay in the L1 cache.
_BLOCK = 256


@nb.njit(cache=True, nogil=True, error_model='numpy', fastmath=_FMA)
def dubins_lengths_kernel(x1, y1, theta1, x2, y2, theta2, turning_radius, out):
    """Fill ``out[i]`` with the length between configurations given as 1-D arrays."""
    n = out.shape[0]
    args = np.empty((6, _BLOCK))
    for start in range(0, n, _BLOCK):
        size = min(_BLOCK, n - start)
        for k in range(size):
            i = start + k
            (args[0, k], args[1, k], args[2, k], args[3, k], args[4, k],
             args[5, k]) = _relative(x1[i], y1[i], theta1[i], x2[i], y2[i], theta2[i],
                                     turning_radius)
        block = out[start:start + size]
        batch_lengths(args[0, :size], args[1, :size], args[2, :size], args[3, :size],
                      args[4, :size], args[5, :size], block)
        for k in range(size):
            block[k] *= turning_radius


@nb.njit(cache=True, nogil=True, error_model='numpy', fastmath=_FMA)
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


@nb.njit(cache=True, nogil=True, error_model='numpy', fastmath=_FMA)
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


@nb.njit(cache=True, nogil=True, error_model='numpy', fastmath=_FMA)
def _sample_legs(starts, ends, turning_radius, step, steering):
    """
    Sample consecutive maneuvers starts[i] -> ends[i] as one array (the joints once).

    Returns (poses (M, 3), the leg of each row, its distance along that leg, the legs'
    lengths): each leg's rows as :func:`sample_maneuver` gives them, the first row of
    every leg after the first left out (the previous leg's last).
    """
    m = starts.shape[0]
    lengths = np.empty(m)
    total = 1
    for i in range(m):
        lengths[i] = dubins_word_kernel(starts[i, 0], starts[i, 1], starts[i, 2], ends[i, 0],
                                        ends[i, 1], ends[i, 2], turning_radius)[0]
        inner = int(math.ceil(lengths[i] / step - 1e-9)) if lengths[i] > 0.0 else 0
        total += max(inner, 1)
    poses = np.empty((total, 3))
    legs = np.empty(total, dtype=np.int64)
    along = np.empty(total)
    row = 0
    for i in range(m):
        leg = _sample_maneuver(starts[i, 0], starts[i, 1], starts[i, 2], ends[i, 0],
                               ends[i, 1], ends[i, 2], turning_radius, step, steering)
        last = leg.shape[0] - 1
        for j in range(0 if i == 0 else 1, last + 1):
            # Element-wise: a row assignment compiles numba's broadcasting (2.4 s cold).
            poses[row, 0] = leg[j, 0]
            poses[row, 1] = leg[j, 1]
            poses[row, 2] = leg[j, 2]
            legs[row] = i
            along[row] = lengths[i] if j == last else min(j * step, lengths[i])
            row += 1
    return poses[:row], legs[:row], along[:row], lengths


def sample_legs(starts, ends, turning_radius: float, step: float):
    """
    Return poses every ``step`` metres along consecutive maneuvers, with where each lies.

    ``starts`` and ``ends`` (m, 3) configurations, ``ends[i]`` the next leg's start;
    returns (poses (M, 3) as :func:`sample_maneuver` gives each leg, the joints once;
    each row's leg; its distance along that leg in metres; each leg's length).
    """
    a = _as_configurations(starts, 'starts')
    b = _as_configurations(ends, 'ends')
    return runnable(_sample_legs)(a, b, check_turning_radius(turning_radius),
                                  check_positive_number(step, 'step'), _WORD_STEERING)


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
    if is_interpreting():
        # Interpreted, the scalar kernel is the faster one: 35 us a length against the
        # batch's 63 us (laid out for SIMD).
        length = interpreted(dubins_length_kernel)
        for i, (x1, y1, theta1, x2, y2, theta2) in enumerate(zip(*a.T, *b.T)):
            out[i] = length(x1, y1, theta1, x2, y2, theta2, r)
        return out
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
