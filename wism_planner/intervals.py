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

from .dubins import _atan2, _mod2pi, check_turning_radius, dubins_length_kernel, TWO_PI

# Headings within this angle outside an interval still count as inside.  Erring on the
# permissive side can only lower the DIP, which keeps it a valid lower bound.
_ANGLE_TOL = 1e-9
# Points closer than this (in turning radii) are treated as coincident.
_COINCIDENT = 1e-12


@nb.njit(cache=True, nogil=True, error_model='numpy')
def _inside(heading, start, width):
    return _mod2pi(heading - start + _ANGLE_TOL) <= width + 2.0 * _ANGLE_TOL


@nb.njit(cache=True, nogil=True, error_model='numpy')
def _bound_to_free(x1, y1, h, x2, y2, a2, w2):
    """
    Shortest path leaving p1 with heading ``h`` and arriving at p2 in [a2, a2 + w2].

    Families with a free arrival heading: LS, RS, LR and RL (both circle tangencies).
    Returns (length, arrival heading); length is inf when none is feasible.
    """
    best = np.inf
    best_end = 0.0
    sh = math.sin(h)
    ch = math.cos(h)
    for turn in (1.0, -1.0):
        # Centre of the turning circle on the left (turn = 1) or right (turn = -1).
        cx = x1 - turn * sh
        cy = y1 + turn * ch
        vx = x2 - cx
        vy = y2 - cy
        dist = math.sqrt(vx * vx + vy * vy)
        # C S: tangent from the circle to p2.
        if dist >= 1.0:
            straight = math.sqrt(max(dist * dist - 1.0, 0.0))
            psi = _atan2(vy, vx) + turn * _atan2(1.0, straight)
            length = _mod2pi(turn * (psi - h)) + straight
            if length < best and _inside(psi, a2, w2):
                best = length
                best_end = psi
        # C C: a circle of the opposite turn through p2, tangent to the first one:
        # its centre is 2 radii from (cx, cy) and 1 radius from p2.
        if 1.0 <= dist <= 3.0 and dist > 0.0:
            along = (dist * dist + 3.0) / (2.0 * dist)
            across = math.sqrt(max(4.0 - along * along, 0.0))
            ux = vx / dist
            uy = vy / dist
            for side in (1.0, -1.0):
                c2x = cx + along * ux - side * across * uy
                c2y = cy + along * uy + side * across * ux
                # Heading at the tangency point, then at p2 on the second circle.
                h_mid = _atan2(c2y - cy, c2x - cx) + turn * 0.5 * math.pi
                h_end = _atan2(y2 - c2y, x2 - c2x) - turn * 0.5 * math.pi
                length = _mod2pi(turn * (h_mid - h)) + _mod2pi(turn * (h_mid - h_end))
                if length < best and _inside(h_end, a2, w2):
                    best = length
                    best_end = h_end
    return best, best_end


@nb.njit(cache=True, nogil=True, error_model='numpy')
def dip_kernel(x1, y1, a1, w1, x2, y2, a2, w2):
    """
    DIP at unit turning radius: returns (length, start heading, end heading).

    Intervals are (start, width) with width in [0, 2*pi]; headings in radians.
    """
    dx = x2 - x1
    dy = y2 - y1
    d = math.sqrt(dx * dx + dy * dy)
    if d < _COINCIDENT:
        if _inside(a1, a2, w2):
            return 0.0, a1, a1
        if _inside(a2, a1, w1):
            return 0.0, a2, a2
    phi = _atan2(dy, dx)
    # S: nothing beats the straight segment.
    if _inside(phi, a1, w1) and _inside(phi, a2, w2):
        return d, phi, phi
    best = np.inf
    h1_best = a1
    h2_best = a2
    # C+ with both headings free: one arc longer than pi through both points.
    if d < 2.0:
        alpha = math.asin(0.5 * d)
        length = 2.0 * (math.pi - alpha)
        for h1, h2 in ((phi + math.pi + alpha, phi + math.pi - alpha),
                       (phi + math.pi - alpha, phi + math.pi + alpha)):
            if length < best and _inside(h1, a1, w1) and _inside(h2, a2, w2):
                best = length
                h1_best = h1
                h2_best = h2
    # Both headings on interval bounds: plain Dubins maneuvers.
    for h1 in (a1, a1 + w1):
        for h2 in (a2, a2 + w2):
            length = dubins_length_kernel(x1, y1, h1, x2, y2, h2, 1.0)
            if length < best:
                best = length
                h1_best = h1
                h2_best = h2
    # Start heading on a bound, arrival free.
    for h1 in (a1, a1 + w1):
        length, h2 = _bound_to_free(x1, y1, h1, x2, y2, a2, w2)
        if length < best:
            best = length
            h1_best = h1
            h2_best = h2
    # Arrival on a bound, start free: the same families on the reversed path
    # (reversing a path and turning every heading by pi keeps its length).
    for h2 in (a2, a2 + w2):
        length, h1r = _bound_to_free(x2, y2, h2 + math.pi, x1, y1, a1 + math.pi, w1)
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
