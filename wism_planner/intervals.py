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
The Dubins Interval Problem (DIP): the lower-bound edge cost of IRIS.

The DIP is the shortest Dubins path from point p1, leaving with a heading anywhere
in the interval I1 = [a1, a1 + w1] (counter-clockwise from a1), to point p2,
arriving with a heading in I2 = [a2, a2 + w2] (Manyam et al., arXiv:1507.06980).
The minimum is attained by one of a few closed-form families; every family below is
a feasible path, so the minimum over them is the DIP whenever the optimum's family is
among them.  All kernels work at unit turning radius.
"""

import math

import numba as nb
import numpy as np

from .dubins import (_atan2, _FMA, _in_arc, _mod2pi, _sincos, _turn_angle,
                     check_turning_radius, chord_frame, shortest_length, to_chord, TWO_PI)

# Headings within this angle outside an interval still count as inside.  Erring on the
# permissive side can only lower the DIP, which keeps it a valid lower bound.
_ANGLE_TOL = 1e-9
# Points closer than this (in turning radii) are treated as coincident.
_COINCIDENT = 1e-12


@nb.njit(cache=True, nogil=True, error_model='numpy')
def _inside(heading, start, width):
    return _mod2pi(heading - start + _ANGLE_TOL) <= width + 2.0 * _ANGLE_TOL


@nb.njit(cache=True, nogil=True, error_model='numpy', fastmath=_FMA)
def _in_interval(low_x, low_y, high_x, high_y, width, vx, vy, norm):
    """Whether direction v (of length ``norm``) lies in the interval between two directions."""
    return _in_arc(low_x, low_y, high_x, high_y, width, vx, vy, 2.0 * _ANGLE_TOL * norm)


@nb.njit(cache=True, nogil=True, error_model='numpy', fastmath=_FMA)
def _bound_to_free(x1, y1, h, sh, ch, x2, y2, low_x, low_y, high_x, high_y, width, best):
    """
    Shortest path shorter than ``best`` from p1 at heading ``h`` to p2 in an interval.

    The interval has ``width`` and bounds of directions (low_x, low_y), (high_x, high_y).
    Families with a free arrival heading: LS, RS, LR and RL (both circle tangencies).
    ``sh, ch`` are the sine and cosine of ``h``.  Returns (length, arrival heading);
    length is inf when none is feasible and shorter.  An atan2 is evaluated only for a
    path that arrives in the interval.
    """
    best_end = 0.0
    for turn in (1.0, -1.0):
        # Centre of the turning circle on the left (turn = 1) or right (turn = -1).
        cx = x1 - turn * sh
        cy = y1 + turn * ch
        vx = x2 - cx
        vy = y2 - cy
        dist2 = vx * vx + vy * vy
        dist = math.sqrt(dist2)
        # C S: the tangent from the circle to p2 leaves along v turned by atan(turn / straight),
        # the product with straight + turn i.
        if dist >= 1.0:
            straight = math.sqrt(max(dist2 - 1.0, 0.0))
            tx = vx * straight - turn * vy
            ty = vy * straight + turn * vx
            inside = _in_interval(low_x, low_y, high_x, high_y, width, tx, ty, dist2)
            if straight < best and inside:
                arc = _turn_angle(turn * (ch * ty - sh * tx), ch * tx + sh * ty)
                if arc + straight < best:
                    best = arc + straight
                    best_end = h + turn * arc
        # C C: a circle of the opposite turn through p2, tangent to the first one:
        # its centre is 2 radii from (cx, cy) and 1 radius from p2.
        if 1.0 <= dist <= 3.0:
            along = (dist2 + 3.0) / (2.0 * dist)
            across = math.sqrt(max(4.0 - along * along, 0.0))
            ux = vx / dist
            uy = vy / dist
            for side in (1.0, -1.0):
                c2x = cx + along * ux - side * across * uy
                c2y = cy + along * uy + side * across * ux
                # Directions at the tangency point and at p2: the radii turned by a right angle.
                mx = -turn * (c2y - cy)
                my = turn * (c2x - cx)
                ex = turn * (y2 - c2y)
                ey = -turn * (x2 - c2x)
                if _in_interval(low_x, low_y, high_x, high_y, width, ex, ey, 1.0):
                    arc1 = _turn_angle(turn * (ch * my - sh * mx), ch * mx + sh * my)
                    arc2 = _turn_angle(turn * (ex * my - ey * mx), ex * mx + ey * my)
                    if arc1 + arc2 < best:
                        best = arc1 + arc2
                        best_end = h + turn * (arc1 - arc2)
    return best, best_end


@nb.njit(cache=True, nogil=True, error_model='numpy', fastmath=_FMA)
def reach_length(x1, y1, h, x2, y2):
    """Shortest path (unit turning radius) from p1 at heading ``h`` to p2, any arrival."""
    sh, ch = _sincos(h)
    return _bound_to_free(x1, y1, h, sh, ch, x2, y2, 1.0, 0.0, 1.0, 0.0, 2.0 * math.pi,
                          np.inf)[0]


@nb.njit(cache=True, nogil=True, error_model='numpy', fastmath=_FMA)
def dip_kernel(x1, y1, a1, w1, x2, y2, a2, w2):
    """
    DIP at unit turning radius: returns (length, start heading, end heading).

    Intervals are (start, width) with width in [0, 2*pi]; headings in radians.
    """
    dx = x2 - x1
    dy = y2 - y1
    ux, uy, d = chord_frame(dx, dy)
    if d < _COINCIDENT:
        if _inside(a1, a2, w2):
            return 0.0, a1, a1
        if _inside(a2, a1, w1):
            return 0.0, a2, a2
    # Directions of the four interval bounds.
    b1 = a1 + w1
    b2 = a2 + w2
    s1, c1 = _sincos(a1)
    t1, e1 = _sincos(b1)
    s2, c2 = _sincos(a2)
    t2, e2 = _sincos(b2)
    # S: nothing beats the straight segment.
    if (_in_interval(c1, s1, e1, t1, w1, ux, uy, 1.0)
            and _in_interval(c2, s2, e2, t2, w2, ux, uy, 1.0)):
        phi = _atan2(dy, dx)
        return d, phi, phi
    best = np.inf
    h1_best = a1
    h2_best = a2
    # C+ with both headings free: one arc longer than pi through both points, leaving
    # and arriving at pi +- alpha from the chord, sin(alpha) = d / 2.
    if d < 2.0:
        sin_alpha = 0.5 * d
        cos_alpha = math.sqrt(max(1.0 - sin_alpha * sin_alpha, 0.0))
        for sign in (1.0, -1.0):
            start_x = -(ux * cos_alpha - sign * uy * sin_alpha)
            start_y = -(uy * cos_alpha + sign * ux * sin_alpha)
            end_x = -(ux * cos_alpha + sign * uy * sin_alpha)
            end_y = -(uy * cos_alpha - sign * ux * sin_alpha)
            if (_in_interval(c1, s1, e1, t1, w1, start_x, start_y, 1.0)
                    and _in_interval(c2, s2, e2, t2, w2, end_x, end_y, 1.0)):
                alpha = _atan2(sin_alpha, cos_alpha)
                length = 2.0 * (math.pi - alpha)
                if length < best:
                    phi = _atan2(dy, dx)
                    best = length
                    h1_best = phi + math.pi + sign * alpha
                    h2_best = phi + math.pi - sign * alpha
    # Both headings on interval bounds: plain Dubins maneuvers.
    for h1, s, c in ((a1, s1, c1), (b1, t1, e1)):
        sa, ca = to_chord(s, c, ux, uy)
        for h2, s_end, c_end in ((a2, s2, c2), (b2, t2, e2)):
            sb, cb = to_chord(s_end, c_end, ux, uy)
            length = shortest_length(sa, ca, sb, cb, _mod2pi(h2 - h1), d)
            if length < best:
                best = length
                h1_best = h1
                h2_best = h2
    # Start heading on a bound, arrival free.
    for h1, s, c in ((a1, s1, c1), (b1, t1, e1)):
        length, h2 = _bound_to_free(x1, y1, h1, s, c, x2, y2, c2, s2, e2, t2, w2, best)
        if length < best:
            best = length
            h1_best = h1
            h2_best = h2
    # Arrival on a bound, start free: the same families on the reversed path
    # (reversing a path and turning every heading by pi keeps its length).
    for h2, s, c in ((a2, s2, c2), (b2, t2, e2)):
        length, h1r = _bound_to_free(x2, y2, h2 + math.pi, -s, -c, x1, y1, -c1, -s1, -e1, -t1,
                                     w1, best)
        if length < best:
            best = length
            h1_best = h1r + math.pi
            h2_best = h2
    return best, _mod2pi(h1_best), _mod2pi(h2_best)


def _interval(interval, name):
    start, width = (float(v) for v in interval)
    if not (math.isfinite(start) and math.isfinite(width)) or not 0.0 <= width <= TWO_PI:
        raise ValueError(f'{name} must be (start, width) with 0 <= width <= 2*pi; got {interval}')
    return start, width


def dip_length(p1, interval1, p2, interval2, turning_radius: float = 1.0):
    """
    Solve the Dubins Interval Problem between two points.

    :param p1: start point (x, y) in metres.
    :param interval1: allowed start headings as (start, width), radians, counter-clockwise.
    :param p2: end point (x, y).
    :param interval2: allowed arrival headings as (start, width).
    :param turning_radius: minimum turning radius in metres.
    :return: (length in metres, start heading, end heading) of the shortest such path.
    :raises ValueError: on non-finite input or an invalid interval.
    """
    x1, y1 = (float(v) for v in p1)
    x2, y2 = (float(v) for v in p2)
    a1, w1 = _interval(interval1, 'interval1')
    a2, w2 = _interval(interval2, 'interval2')
    r = check_turning_radius(turning_radius)
    if not all(math.isfinite(v) for v in (x1, y1, x2, y2)):
        raise ValueError('points must be finite')
    length, h1, h2 = dip_kernel(x1 / r, y1 / r, a1, w1, x2 / r, y2 / r, a2, w2)
    return float(length) * r, float(h1), float(h2)
