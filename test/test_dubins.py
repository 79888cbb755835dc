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


import math

from hypothesis import assume, given, settings
from hypothesis import strategies as st
import numpy as np
import pytest

from wism_planner import kernel_cache
from wism_planner.dubins import (_atan2, _sincos, dubins_length, dubins_lengths,
                                 dubins_lengths_kernel, dubins_maneuver, relative_sincos,
                                 sample_legs, sample_maneuver, WORDS)


def ompl_lengths(starts, ends, turning_radius):
    # OMPL (PyPI ompl) has no rosdep key: colcon test skips these checks without it.
    ob = pytest.importorskip('ompl.base')
    space = ob.DubinsStateSpace(turning_radius)
    a = space.allocState()
    b = space.allocState()
    out = np.empty(len(starts))
    for i, (s, e) in enumerate(zip(starts, ends)):
        a.setX(s[0])
        a.setY(s[1])
        a.setYaw(s[2])
        b.setX(e[0])
        b.setY(e[1])
        b.setYaw(e[2])
        out[i] = space.distance(a, b)
    return out


@pytest.mark.parametrize('turning_radius', [0.25, 1.0, 3.7])
def test_batch_matches_ompl(turning_radius):
    """Batch and scalar kernels agree with OMPL's DubinsStateSpace on 40k random pairs."""
    rng = np.random.default_rng(int(turning_radius * 100))
    n = 40_000
    spread = rng.choice([0.5, 3.0, 20.0], size=(n, 1)) * turning_radius
    starts = np.column_stack([rng.normal(size=(n, 2)) * spread, rng.uniform(-10, 10, n)])
    ends = np.column_stack([rng.normal(size=(n, 2)) * spread, rng.uniform(-10, 10, n)])
    ours = dubins_lengths(starts, ends, turning_radius)
    ref = ompl_lengths(starts, ends, turning_radius)
    scale = np.maximum(ref, turning_radius)
    assert np.max(np.abs(ours - ref) / scale) <= 1e-9
    # The scalar kernel prunes words by lower bounds: a wrong bound shows as a longer path.
    scalar = np.array([dubins_length(s, e, turning_radius) for s, e in zip(starts, ends)])
    assert np.max(np.abs(scalar - ref) / scale) <= 1e-9


def test_interpreted_lengths_and_samples_match_ompl_and_their_legs():
    """Run by the interpreter (first-aid plans), the kernels agree with OMPL and themselves."""
    rng = np.random.default_rng(7)
    n = 300
    spread = rng.choice([0.01, 0.5, 3.0, 20.0], size=(n, 1))
    starts = np.column_stack([rng.normal(size=(n, 2)) * spread, rng.uniform(-10, 10, n)])
    ends = np.column_stack([rng.normal(size=(n, 2)) * spread, rng.uniform(-10, 10, n)])
    edge_starts, edge_ends = zip(*[(start, end) for start, end, r in EDGE_CASES if r == 1.0])
    starts = np.vstack([starts, edge_starts])
    ends = np.vstack([ends, edge_ends])
    with kernel_cache.interpreting():
        ours = dubins_lengths(starts, ends, 1.0)
        poses, leg, along, lengths = sample_legs(starts[:40], ends[:40], 1.0, 0.05)
    ref = ompl_lengths(starts, ends, 1.0)
    assert np.max(np.abs(ours - ref) / np.maximum(ref, 1.0)) <= 1e-9
    assert np.allclose(lengths, ref[:40], rtol=1e-9, atol=1e-9)
    # Each leg's rows run from its start to its end, step by step along it.
    for i in range(40):
        rows = poses[leg == i]
        assert np.allclose(rows[-1, :2], ends[i, :2], atol=1e-6)
        assert np.all(np.diff(along[leg == i]) > 0.0)
    # Outside the block the kernels are the compiled ones again.
    assert kernel_cache.runnable(dubins_lengths_kernel) is dubins_lengths_kernel


EDGE_CASES = [
    ((0.0, 0.0, math.pi / 2), (1.0, 0.0, -math.pi / 2), 1.0),  # LRL is the shortest
    ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0), 1.0),  # identical configurations
    ((1.0, 2.0, 3.0), (1.0, 2.0, 3.0), 1.0),  # identical, heading not along the x-axis
    ((1.0, 2.0, 3.0), (1.0, 2.0, 3.0 - 4 * math.pi), 1.0),  # identical up to whole turns
    ((0.0, 0.0, 0.0), (0.0, 0.0, math.pi), 1.0),  # coincident points, opposite headings
    ((0.0, 0.0, 0.0), (0.0, 0.0, 1e-3), 1.0),  # coincident points, small heading change
    ((0.0, 0.0, 0.0), (1.0, 1.0, math.pi / 2), 1.0),  # goal on the left turning circle
    ((0.0, 0.0, 0.0), (1.0, -1.0, -math.pi / 2), 1.0),  # goal on the right turning circle
    ((0.0, 0.0, 0.0), (2.0, 0.0, math.pi), 1.0),  # half circle
    ((0.0, 0.0, 0.0), (1e-12, 0.0, 0.0), 1.0),  # tiny distance
    ((0.0, 0.0, 0.3), (1e6, -2e6, 2.0), 1.0),  # huge distance
    ((0.0, 0.0, 0.3), (1.0, 2.0, -2.0), 25.0),  # large radius
    ((5.0, -3.0, 0.3), (5.1, -2.9, 0.2), 1e-3),  # small radius
    ((0.0, 0.0, 0.0), (4.0, 0.0, 0.0), 1.0),  # straight along the heading
    ((0.0, 0.0, 0.0), (-4.0, 0.0, 0.0), 1.0),  # straight behind
]


@pytest.mark.parametrize('start, end, turning_radius', EDGE_CASES)
def test_edge_cases_match_ompl(start, end, turning_radius):
    """Listed edge cases (coincident points, goal on the circle, CCC, scales) match OMPL."""
    ref = ompl_lengths([start], [end], turning_radius)[0]
    ours = dubins_length(start, end, turning_radius)
    assert ours == pytest.approx(ref, rel=1e-9, abs=1e-9 * turning_radius)
    assert dubins_lengths([start], [end], turning_radius)[0] == pytest.approx(ours, abs=1e-12)


@pytest.mark.parametrize('chord', [1e-12, 5.96e-8, 1e-6])
@pytest.mark.parametrize('angle', [0.0, 1.0, math.pi, 9.0, -2.5])
def test_tiny_aligned_chords_cost_their_length(chord, angle):
    """Heading along a chord far below the radius: the straight chord (never shorter)."""
    # Away from the origin a 1e-12 chord's direction is lost to rounding (ulp(3) / 1e-12).
    x, y = (0.0, 0.0) if chord < 1e-9 else (3.0, -1.0)
    start = (x, y, angle)
    end = (x + chord * math.cos(angle), y + chord * math.sin(angle), angle)
    for r in (1.0, 3.0):
        assert dubins_length(start, end, r) == pytest.approx(chord, rel=1e-6)
        assert dubins_maneuver(start, end, r).length == pytest.approx(chord, rel=1e-6)
        batch = dubins_lengths(np.array([start]), np.array([end]), r)
        assert batch[0] == pytest.approx(chord, rel=1e-6)


def test_tiny_heading_change_is_a_loop():
    """Turning by 1e-7 on the spot needs a full loop (OMPL rounds it to 0 below 5e-7)."""
    assert dubins_length((0, 0, 0), (0, 0, 1e-7), 2.0) == pytest.approx(4 * math.pi, abs=1e-5)


def test_lrl_word():
    """(0,0,pi/2) -> (1,0,-pi/2) at unit radius is an LRL maneuver with a middle arc > pi."""
    m = dubins_maneuver((0, 0, math.pi / 2), (1, 0, -math.pi / 2))
    assert m.word == 'LRL'
    assert m.segments[1] > math.pi
    assert sum(m.segments) == pytest.approx(m.length, abs=1e-12)


def test_polynomial_kernels_match_libm():
    """The inlined sin/cos and atan2 kernels agree with libm to two ulp of the range."""
    ulp = math.ulp(1.0)
    rng = np.random.default_rng(5)
    quarter = np.arange(-40, 41) * (math.pi / 4)
    angles = np.concatenate([rng.uniform(-50, 50, 3000), rng.uniform(-1e4, 1e4, 300), quarter,
                             np.nextafter(quarter, math.inf), np.nextafter(quarter, -math.inf),
                             [0.0, -0.0, 1e-300, -1e-20, 2.0 ** 20]])
    for theta in angles.tolist():
        s, c = _sincos(theta)
        assert abs(s - math.sin(theta)) <= 2 * ulp and abs(c - math.cos(theta)) <= 2 * ulp
        ux, uy = math.cos(theta * 0.7 + 1.0), math.sin(theta * 0.7 + 1.0)
        sa, ca = relative_sincos(theta, ux, uy)
        assert abs(sa - (math.sin(theta) * ux - math.cos(theta) * uy)) <= 3 * ulp
        assert abs(ca - (math.cos(theta) * ux + math.sin(theta) * uy)) <= 3 * ulp
    # Octant and range-reduction boundaries, axes (signed zeros: the angle mod 2*pi), scales.
    points = [(math.tan(math.pi / 12), 1.0), (1.0, 1.0), (-1.0, 1.0), (0.0, 1.0), (1.0, 0.0),
              (0.0, -1.0), (-0.0, -1.0), (-1.0, -0.0), (3e-300, 1e-300), (1e300, -2e300)]
    points += [tuple(p) for p in rng.normal(size=(3000, 2)) * rng.choice([1e-8, 1.0, 1e8],
                                                                         (3000, 1))]
    for y, x in points:
        error = math.remainder(_atan2(y, x) - math.atan2(y, x), 2 * math.pi)
        assert abs(error) <= 2 * math.ulp(math.pi)


def drive(pose, steering, length, turning_radius):
    """Return the pose after driving ``length`` with steering +1 (left), -1 (right), 0."""
    x, y, theta = pose
    if steering == 0:
        return x + length * math.cos(theta), y + length * math.sin(theta), theta
    r = steering * turning_radius
    turned = theta + length / r
    return x + r * (math.sin(turned) - math.sin(theta)), \
        y - r * (math.cos(turned) - math.cos(theta)), turned


# Arcs at the loop and existence thresholds: none, rounding noise, just short of a full turn.
THRESHOLD_ARCS = [0.0, 1e-15, 1e-12, 1e-9, 1e-7, math.pi, 2 * math.pi - 1e-9,
                  2 * math.pi - 1e-12]


def test_ccc_paths_bound_the_length_and_maneuvers_reach_the_end():
    """
    Driving LRL or RLR arcs, threshold arcs included, ends where no maneuver is longer.

    The driven path is a feasible one: the shortest is no longer.  The maneuver's segments
    add up to its length, scalar and batch agree, and driving them reaches the end.  A
    middle arc of pi (the circles touch) is ill-conditioned: its sine rounds by 1e-16, its
    angle by 1e-8.
    """
    rng = np.random.default_rng(11)
    r = 0.8
    starts = []
    driven = []
    ends = []
    for _ in range(3000):
        start = (*rng.uniform(-3, 3, 2), rng.uniform(-4, 4))
        outer = 1 if rng.random() < 0.5 else -1
        arcs = [rng.choice(THRESHOLD_ARCS) if rng.random() < 0.4 else rng.uniform(0, 2 * math.pi)
                for _ in range(2)]
        middle = rng.uniform(math.pi, 2 * math.pi) if rng.random() < 0.8 else math.pi
        pose = start
        for steering, arc in zip((outer, -outer, outer), (arcs[0], middle, arcs[1])):
            pose = drive(pose, steering, arc * r, r)
        starts.append(start)
        driven.append((arcs[0] + middle + arcs[1]) * r)
        ends.append(pose)
    assert_no_longer_than_driven(starts, ends, driven, r)


def test_csc_paths_bound_the_length_and_maneuvers_reach_the_end():
    """
    Driving CSC arcs, threshold arcs and straights included, ends where no maneuver is longer.

    The scalar kernel evaluates LSR or RSL only where a lower bound from the straight
    segment's side beats the shortest so far: a wrong bound (at a turn just short of a
    full one, snapped to none) shows as a longer path than the batch kernel's.
    """
    rng = np.random.default_rng(12)
    r = 1.3
    straights = [0.0, 1e-12, 1e-9, 1e-6]
    starts = []
    driven = []
    ends = []
    for _ in range(3000):
        start = (*rng.uniform(-3, 3, 2), rng.uniform(-4, 4))
        first, last = rng.choice([-1, 1], 2)
        arcs = [rng.choice(THRESHOLD_ARCS) if rng.random() < 0.4 else rng.uniform(0, 2 * math.pi)
                for _ in range(2)]
        straight = rng.choice(straights) if rng.random() < 0.2 else rng.uniform(0, 6)
        pose = start
        for steering, length in zip((first, 0, last), (arcs[0] * r, straight * r, arcs[1] * r)):
            pose = drive(pose, steering, length, r)
        starts.append(start)
        driven.append((arcs[0] + straight + arcs[1]) * r)
        ends.append(pose)
    assert_no_longer_than_driven(starts, ends, driven, r)


def assert_no_longer_than_driven(starts, ends, driven, r):
    """Assert the maneuvers are no longer than driven paths and their segments reach the end."""
    batch = dubins_lengths(starts, ends, r)
    for start, end, length, batch_length in zip(starts, ends, driven, batch):
        shortest = dubins_length(start, end, r)
        assert shortest <= length + 1e-7 * r
        assert batch_length == pytest.approx(shortest, abs=1e-9)
        maneuver = dubins_maneuver(start, end, r)
        assert sum(maneuver.segments) == pytest.approx(maneuver.length, abs=1e-12)
        pose = start
        for letter, segment in zip(maneuver.word, maneuver.segments):
            pose = drive(pose, {'L': 1, 'S': 0, 'R': -1}[letter], segment, r)
        assert math.hypot(pose[0] - end[0], pose[1] - end[1]) <= 1e-6
        assert abs(math.remainder(pose[2] - end[2], 2 * math.pi)) <= 1e-8


def test_heading_wrapping():
    """Headings that differ by whole turns give the same length."""
    a = dubins_length((0, 0, 0.4), (2, 1, -1.0))
    b = dubins_length((0, 0, 0.4 + 6 * math.pi), (2, 1, -1.0 - 4 * math.pi))
    assert a == pytest.approx(b, abs=1e-12)


def test_maneuver_matches_length():
    """dubins_maneuver's segments add up to dubins_length on random pairs."""
    rng = np.random.default_rng(3)
    for _ in range(500):
        s = (*rng.normal(size=2) * 2, rng.uniform(-4, 4))
        e = (*rng.normal(size=2) * 2, rng.uniform(-4, 4))
        m = dubins_maneuver(s, e, 0.7)
        assert m.word in WORDS
        assert sum(m.segments) == pytest.approx(m.length, abs=1e-9)
        assert m.length == pytest.approx(dubins_length(s, e, 0.7), abs=1e-9)


coord = st.floats(-20, 20, allow_nan=False)
angle = st.floats(-10, 10, allow_nan=False)
radius = st.floats(0.05, 5.0)


@settings(max_examples=300, deadline=None)
@given(coord, coord, angle, coord, coord, angle, radius, coord, coord, angle)
def test_invariances(x1, y1, t1, x2, y2, t2, r, tx, ty, rot):
    """Length is invariant to rigid motions, mirroring and reversal, and lies in its bounds."""
    # Dubins length is discontinuous: a move that rounds a separation far below the
    # coordinates' ulp changes the geometry, so such pairs are left out.
    separation = math.hypot(x2 - x1, y2 - y1)
    magnitude = 1.0 + abs(tx) + abs(ty) + abs(x1) + abs(y1) + abs(x2) + abs(y2)
    assume(separation == 0.0 or separation > 1e-9 * magnitude)
    base = dubins_length((x1, y1, t1), (x2, y2, t2), r)
    c, s = math.cos(rot), math.sin(rot)

    def move(x, y, t):
        return (c * x - s * y + tx, s * x + c * y + ty, t + rot)

    tol = 1e-7 * max(1.0, base)
    assert dubins_length(move(x1, y1, t1), move(x2, y2, t2), r) == pytest.approx(base, abs=tol)
    assert dubins_length((x1, -y1, -t1), (x2, -y2, -t2), r) == pytest.approx(base, abs=tol)
    reverse = dubins_length((x2, y2, t2 + math.pi), (x1, y1, t1 + math.pi), r)
    assert reverse == pytest.approx(base, abs=tol)
    euclid = math.hypot(x2 - x1, y2 - y1)
    assert euclid - 1e-9 <= base <= euclid + 4 * math.pi * r + 1e-9


@settings(max_examples=200, deadline=None)
@given(coord, coord, angle, coord, coord, angle, radius, st.floats(0.01, 2.0))
def test_samples_follow_the_maneuver(x1, y1, t1, x2, y2, t2, r, step):
    """
    Samples follow the maneuver.

    They start and end exactly at the configurations (yaw wrapped to [-pi, pi)), lie
    `step` apart along a continuous curve of the reported length, and their headings match
    the motion.
    """
    length = dubins_length((x1, y1, t1), (x2, y2, t2), r)
    poses = sample_maneuver((x1, y1, t1), (x2, y2, t2), r, step)
    assert tuple(poses[0, :2]) == (x1, y1)
    assert tuple(poses[-1, :2]) == (x2, y2)
    assert np.all((-math.pi <= poses[:, 2]) & (poses[:, 2] < math.pi))
    for pose, yaw in ((poses[0], t1), (poses[-1], t2)):
        assert abs(math.remainder(pose[2] - yaw, 2 * math.pi)) <= 1e-12
    assert len(poses) == max(math.ceil(length / step - 1e-9), 1) + 1
    chords = np.hypot(*np.diff(poses[:, :2], axis=0).T)
    # A chord never exceeds its arc (step); the polyline approaches the length.
    assert np.all(chords <= step + 1e-9)
    assert chords.sum() <= length + 1e-9
    assert chords.sum() >= length - len(chords) * step * (step / r) ** 2 / 12 - 1e-9
    # Each chord's direction lies between the headings at its two ends (a turn of at most
    # step / r between samples): it is within step / r of the first heading.
    moving = chords > 1e-9
    direction = np.arctan2(*np.diff(poses[:, 1::-1], axis=0).T[::1])
    deviation = np.angle(np.exp(1j * (direction - poses[:-1, 2])))
    assert np.all(np.abs(deviation[moving]) <= step / r + 1e-6)


def test_samples_of_zero_length():
    """Identical configurations give the two end poses."""
    poses = sample_maneuver((1, 2, 3), (1, 2, 3), 1.0, 0.1)
    np.testing.assert_array_equal(poses, [[1, 2, 3], [1, 2, 3]])


@pytest.mark.parametrize('bad', [
    {'start': (0, math.nan, 0)}, {'end': (0, 0, math.inf)}, {'turning_radius': 0.0},
    {'turning_radius': -1.0}, {'turning_radius': math.nan}, {'start': (0, 0)},
])
def test_bad_input_raises(bad):
    """Non-finite configurations, bad radii and wrong shapes raise ValueError."""
    args = {'start': (0, 0, 0), 'end': (1, 1, 1), 'turning_radius': 1.0}
    args.update(bad)
    with pytest.raises(ValueError):
        dubins_length(**args)


def test_bad_batch_and_step_raise():
    """Mismatched batches and non-positive steps raise ValueError with the reason."""
    with pytest.raises(ValueError, match='same shape'):
        dubins_lengths(np.zeros((3, 3)), np.zeros((2, 3)))
    with pytest.raises(ValueError, match='row 1'):
        dubins_lengths(np.zeros((3, 3)), [[0, 0, 0], [np.nan, 0, 0], [0, 0, 0]])
    with pytest.raises(ValueError, match='step'):
        sample_maneuver((0, 0, 0), (1, 1, 1), 1.0, 0.0)


@pytest.mark.parametrize('step', [0.07, 0.5, 10.0])
def test_consecutive_legs_are_sampled_as_each_maneuver_alone(step):
    """sample_legs is every leg's sample_maneuver, joints once; along and lengths agree."""
    rng = np.random.default_rng(3)
    states = np.column_stack([rng.uniform(-4.0, 4.0, (9, 2)), rng.uniform(0.0, 7.0, 9)])
    states[4] = states[3]  # a leg of length 0
    starts, ends = states[:-1], states[1:]
    poses, legs, along, lengths = sample_legs(starts, ends, 1.3, step)
    parts = [sample_maneuver(a, b, 1.3, step) for a, b in zip(starts, ends)]
    expected = np.vstack([parts[0]] + [part[1:] for part in parts[1:]])
    assert np.array_equal(poses, expected)
    assert np.array_equal(legs, np.concatenate(
        [np.full(len(parts[0]), 0)] + [np.full(len(part) - 1, i) for i, part in
                                       enumerate(parts) if i > 0]))
    assert np.allclose(lengths, [dubins_length(a, b, 1.3) for a, b in zip(starts, ends)])
    assert np.all(along <= lengths[legs] + 1e-12) and np.all(along >= 0.0)
    # Each leg's last row lies at its end.
    last = np.r_[np.flatnonzero(np.diff(legs)), len(legs) - 1]
    assert np.allclose(along[last], lengths)
