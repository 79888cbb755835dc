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

from msg_adapters import (MarkerTypes, MessageTypes, odometry_to_pose, path_to_cdr,
                          plan_status, polygon_to_points, pose_array_headings,
                          pose_array_to_cdr, pose_array_to_points, pose_stamped_to_pose,
                          poses_to_path, quaternion_to_yaw, rclpy_marker_types,
                          rclpy_message_types, rclpy_status_types, StatusTypes, tour_markers,
                          waypoints_to_pose_array, yaw_to_quaternion)
from msg_adapters.markers import MAX_LABELLED_TARGETS, MAX_LINE_POINTS
import numpy as np
import pytest
from support import import_rclpy
from wism_planner.dtp import solve_dtp, tour_poses

rosbags_typesys = pytest.importorskip('rosbags.typesys')
STORE = rosbags_typesys.get_typestore(rosbags_typesys.Stores.ROS2_JAZZY)
T = STORE.types
TYPES = MessageTypes(
    Point=T['geometry_msgs/msg/Point'], Quaternion=T['geometry_msgs/msg/Quaternion'],
    Pose=T['geometry_msgs/msg/Pose'], PoseStamped=T['geometry_msgs/msg/PoseStamped'],
    PoseArray=T['geometry_msgs/msg/PoseArray'], Path=T['nav_msgs/msg/Path'])
MARKER_TYPES = MarkerTypes(
    Marker=T['visualization_msgs/msg/Marker'], MarkerArray=T['visualization_msgs/msg/MarkerArray'],
    Point=T['geometry_msgs/msg/Point'], Pose=T['geometry_msgs/msg/Pose'],
    Quaternion=T['geometry_msgs/msg/Quaternion'], Vector3=T['geometry_msgs/msg/Vector3'],
    ColorRGBA=T['std_msgs/msg/ColorRGBA'], Duration=T['builtin_interfaces/msg/Duration'],
    extra_fields={
        'texture': T['sensor_msgs/msg/CompressedImage'](
            header=T['std_msgs/msg/Header'](
                stamp=T['builtin_interfaces/msg/Time'](sec=0, nanosec=0), frame_id=''),
            format='', data=np.zeros(0, dtype=np.uint8)),
        'mesh_file': T['visualization_msgs/msg/MeshFile'](
            filename='', data=np.zeros(0, dtype=np.uint8))})


STATUS_TYPES = StatusTypes(DiagnosticStatus=T['diagnostic_msgs/msg/DiagnosticStatus'],
                           KeyValue=T['diagnostic_msgs/msg/KeyValue'])


def header(frame_id='map', sec=12, nanosec=34):
    stamp = T['builtin_interfaces/msg/Time'](sec=sec, nanosec=nanosec)
    return T['std_msgs/msg/Header'](stamp=stamp, frame_id=frame_id)


def round_trip(msg, typename):
    """CDR-serialize and deserialize with the Jazzy definitions, as on the wire."""
    return STORE.deserialize_cdr(STORE.serialize_cdr(msg, typename), typename)


@pytest.mark.parametrize('yaw', [0.0, 0.3, -2.0, math.pi, -math.pi, 7.5, -7.5, 1e6])
def test_yaw_quaternion_round_trip(yaw):
    """Yaw -> the unit quaternion about z with w >= 0 -> the same yaw (mod 2 pi)."""
    x, y, z, w = yaw_to_quaternion(yaw)
    assert (x, y) == (0.0, 0.0)
    assert math.isclose(z * z + w * w, 1.0, rel_tol=1e-12)
    # q and -q are the same rotation; w >= 0 picks one, as tf2 users compare them.
    assert w >= 0.0
    assert math.isclose(abs(z), abs(math.sin(yaw / 2.0)), abs_tol=1e-9)
    back = quaternion_to_yaw(T['geometry_msgs/msg/Quaternion'](x=x, y=y, z=z, w=w))
    assert math.isclose(math.cos(back - yaw), 1.0, abs_tol=1e-12)
    assert -math.pi <= back <= math.pi


@pytest.mark.parametrize('yaw', [math.nan, math.inf, -math.inf])
def test_a_non_finite_yaw_is_rejected(yaw):
    """A NaN or infinite heading raises instead of making a NaN quaternion."""
    with pytest.raises(ValueError, match='yaw'):
        yaw_to_quaternion(yaw)


def test_pose_array_to_points():
    """A serialized PoseArray gives its x, y as an (N, 2) array and its frame."""
    pose = TYPES.Pose
    msg = TYPES.PoseArray(header=header('odom'), poses=[
        pose(position=TYPES.Point(x=x, y=y, z=5.0),
             orientation=TYPES.Quaternion(x=0.0, y=0.0, z=0.0, w=1.0))
        for x, y in [(0.0, 0.0), (3.0, 1.5), (-2.0, 4.0)]])
    points, frame = pose_array_to_points(round_trip(msg, 'geometry_msgs/msg/PoseArray'))
    np.testing.assert_array_equal(points, [[0, 0], [3, 1.5], [-2, 4]])
    assert points.dtype == np.float64 and frame == 'odom'
    empty, _ = pose_array_to_points(TYPES.PoseArray(header=header(), poses=[]))
    assert empty.shape == (0, 2)


def test_polygon_to_points():
    """A serialized PolygonStamped (float32 vertices) gives float64 points and its frame."""
    point32 = T['geometry_msgs/msg/Point32']
    polygon = T['geometry_msgs/msg/Polygon'](points=[point32(x=0.0, y=0.0, z=0.0),
                                                     point32(x=3.0, y=1.5, z=0.0)])
    msg = T['geometry_msgs/msg/PolygonStamped'](header=header(''), polygon=polygon)
    points, frame = polygon_to_points(round_trip(msg, 'geometry_msgs/msg/PolygonStamped'))
    np.testing.assert_array_equal(points, [[0, 0], [3, 1.5]])
    assert frame == ''


def test_path_of_a_tour_survives_serialization():
    """The Path of a solved tour keeps frame, stamp, per-pose headers and passes the targets."""
    targets = np.array([[0.0, 0.0], [3.0, 1.5], [-2.0, 4.0], [1.0, -3.0]])
    solution = solve_dtp(targets, [0, 2, 1, 3], turning_radius=1.0, k_max=64)
    poses = tour_poses(targets, solution.sequence, solution.headings, 1.0, step=0.1)
    msg = round_trip(poses_to_path(poses, header('map', 7, 8), TYPES), 'nav_msgs/msg/Path')
    assert msg.header.frame_id == 'map'
    assert (msg.header.stamp.sec, msg.header.stamp.nanosec) == (7, 8)
    assert len(msg.poses) == len(poses)
    xy = np.array([(p.pose.position.x, p.pose.position.y) for p in msg.poses])
    for p in msg.poses:
        assert p.header.frame_id == 'map' and p.header.stamp.sec == 7
        q = p.pose.orientation
        assert math.isclose(q.x ** 2 + q.y ** 2 + q.z ** 2 + q.w ** 2, 1.0, rel_tol=1e-12)
    # Closed, starting and ending at the first target, through every target.
    np.testing.assert_array_equal(xy[0], targets[0])
    np.testing.assert_array_equal(xy[-1], targets[0])
    for target in targets:
        assert np.min(np.hypot(*(xy - target).T)) == 0.0
    yaws = [quaternion_to_yaw(p.pose.orientation) for p in msg.poses]
    assert np.allclose(np.cos(np.subtract(yaws, poses[:, 2])), 1.0)


def test_waypoints_pose_array():
    """Waypoints carry the targets in visiting order with their headings."""
    points = np.array([[1.0, 2.0], [3.0, 4.0]])
    msg = waypoints_to_pose_array(points, [0.5, -1.0], header('map'), TYPES)
    msg = round_trip(msg, 'geometry_msgs/msg/PoseArray')
    got = [(p.position.x, p.position.y, quaternion_to_yaw(p.orientation)) for p in msg.poses]
    assert got == [pytest.approx((1.0, 2.0, 0.5)), pytest.approx((3.0, 4.0, -1.0))]


def test_waypoints_need_one_heading_per_point():
    """Points and headings of different lengths raise instead of being cut."""
    with pytest.raises(ValueError, match='one heading per point'):
        waypoints_to_pose_array(np.zeros((3, 2)), [0.0, 1.0], header('map'), TYPES)


def marker_check(array, points, headings, poses, frame_id, size):
    """Check a tour's MarkerArray: DELETEALL, targets, order, heading arrows, the path."""
    markers = array.markers
    assert markers[0].action == 3  # DELETEALL (visualization_msgs/Marker)
    by_ns = {}
    for marker in markers[1:]:
        assert marker.header.frame_id == frame_id and marker.action == 0
        q = marker.pose.orientation
        assert math.isclose(q.x ** 2 + q.y ** 2 + q.z ** 2 + q.w ** 2, 1.0, rel_tol=1e-12)
        by_ns.setdefault(marker.ns, []).append(marker)
    assert sorted(by_ns) == ['headings', 'order', 'path', 'targets']
    (targets,) = by_ns['targets']
    assert [(p.x, p.y) for p in targets.points] == [tuple(p) for p in points]
    assert [m.text for m in by_ns['order']] == [str(k) for k in range(len(points))]
    assert len({m.id for m in by_ns['order']}) == len(points)
    for arrow, (x, y), yaw in zip(by_ns['headings'], points, headings):
        assert (arrow.pose.position.x, arrow.pose.position.y) == (x, y)
        assert math.isclose(math.cos(quaternion_to_yaw(arrow.pose.orientation) - yaw), 1.0)
        assert arrow.scale.x == pytest.approx(size)
    (line,) = by_ns['path']
    assert [(p.x, p.y) for p in line.points] == [(x, y) for x, y, _ in poses]


def tour_fixture():
    targets = np.array([[0.0, 0.0], [3.0, 1.5], [-2.0, 4.0], [1.0, -3.0]])
    solution = solve_dtp(targets, [0, 2, 1, 3], turning_radius=2.0, k_max=64)
    poses = tour_poses(targets, solution.sequence, solution.headings, 2.0, step=0.5)
    return targets[solution.sequence], solution.headings, poses


def test_tour_markers_survive_serialization():
    """The markers serialize with the Jazzy definitions and show the tour."""
    points, headings, poses = tour_fixture()
    array = tour_markers(points, headings, poses, header('odom'), MARKER_TYPES, size=2.0)
    array = round_trip(array, 'visualization_msgs/msg/MarkerArray')
    marker_check(array, points, headings, poses, 'odom', 2.0)
    with pytest.raises(ValueError, match='size'):
        tour_markers(points, headings, poses, header('odom'), MARKER_TYPES, size=0.0)


def test_rclpy_generated_classes_build_and_read_the_same_messages():
    """Path, waypoints and markers built from rclpy's classes, read back by the adapters."""
    import_rclpy()
    from geometry_msgs.msg import PolygonStamped, Point32, Pose, PoseArray
    from std_msgs.msg import Header

    points, headings, poses = tour_fixture()
    stamp_header = Header(frame_id='map')
    types = rclpy_message_types()
    path = poses_to_path(poses, stamp_header, types)
    assert len(path.poses) == len(poses) and path.header.frame_id == 'map'
    for stamped, (x, y, yaw) in zip(path.poses, poses):
        assert (stamped.pose.position.x, stamped.pose.position.y) == (x, y)
        assert math.isclose(math.cos(quaternion_to_yaw(stamped.pose.orientation) - yaw), 1.0)
    waypoints = waypoints_to_pose_array(points, headings, stamp_header, types)
    read, frame = pose_array_to_points(waypoints)
    np.testing.assert_array_equal(read, points)
    assert frame == 'map'
    marker_check(tour_markers(points, headings, poses, stamp_header, rclpy_marker_types(),
                              size=2.0), points, headings, poses, 'map', 2.0)
    msg = PoseArray(header=Header(frame_id='odom'), poses=[Pose() for _ in range(3)])
    assert pose_array_to_points(msg)[0].shape == (3, 2)
    polygon = PolygonStamped(header=Header(frame_id='odom'))
    polygon.polygon.points = [Point32(x=1.5, y=-2.0, z=0.0)]
    np.testing.assert_array_equal(polygon_to_points(polygon)[0], [[1.5, -2.0]])


@pytest.mark.parametrize('level, wire', [('ok', 0), ('warn', 1), ('error', 2)])
def test_plan_status_survives_serialization(level, wire):
    """Levels are Jazzy's DiagnosticStatus OK = 0, WARN = 1, ERROR = 2; values keep order."""
    values = {'targets': '12', 'cost': '31.5', 'stop_reason': 'gap'}
    msg = round_trip(plan_status(level, 'planned', values, 'wism_planner', STATUS_TYPES),
                     'diagnostic_msgs/msg/DiagnosticStatus')
    assert msg.level == wire and msg.name == 'wism_planner' and msg.message == 'planned'
    assert [(kv.key, kv.value) for kv in msg.values] == list(values.items())
    with pytest.raises(ValueError, match='level'):
        plan_status('fatal', 'x', {}, 'n', STATUS_TYPES)


def test_plan_status_from_rclpy_classes():
    import_rclpy()
    from diagnostic_msgs.msg import DiagnosticStatus

    msg = plan_status('error', 'rejected: points is empty', {'targets': '0'}, 'wism_planner',
                      rclpy_status_types())
    assert msg.level == DiagnosticStatus.ERROR == b'\x02'
    assert msg.values[0].key == 'targets' and msg.values[0].value == '0'


def test_poses_of_the_vehicle_survive_serialization():
    """PoseStamped, Odometry and PoseArray orientations give (x, y, yaw) and the frame."""
    pose = TYPES.Pose(position=TYPES.Point(x=1.5, y=-2.0, z=3.0),
                      orientation=TYPES.Quaternion(*yaw_to_quaternion(2.5)))
    stamped = round_trip(TYPES.PoseStamped(header=header('map'), pose=pose),
                         'geometry_msgs/msg/PoseStamped')
    (x, y, yaw, z), frame = pose_stamped_to_pose(stamped)
    assert (x, y, z, frame) == (1.5, -2.0, 3.0, 'map') and yaw == pytest.approx(2.5, abs=1e-12)
    covariance = np.zeros(36)
    odometry = T['nav_msgs/msg/Odometry'](
        header=header('odom'), child_frame_id='base_link',
        pose=T['geometry_msgs/msg/PoseWithCovariance'](pose=pose, covariance=covariance),
        twist=T['geometry_msgs/msg/TwistWithCovariance'](
            twist=T['geometry_msgs/msg/Twist'](linear=T['geometry_msgs/msg/Vector3'](
                x=9.0, y=0.0, z=0.0), angular=T['geometry_msgs/msg/Vector3'](
                x=0.0, y=0.0, z=0.0)), covariance=covariance))
    (x, y, yaw, z), frame = odometry_to_pose(round_trip(odometry, 'nav_msgs/msg/Odometry'))
    assert (x, y, z, frame) == (1.5, -2.0, 3.0, 'odom') and yaw == pytest.approx(2.5, abs=1e-12)
    yaws = [0.0, 1.0, -3.0]
    array = TYPES.PoseArray(header=header(), poses=[
        TYPES.Pose(position=TYPES.Point(x=float(k), y=0.0, z=0.0),
                   orientation=TYPES.Quaternion(*yaw_to_quaternion(w)))
        for k, w in enumerate(yaws)])
    headings = pose_array_headings(round_trip(array, 'geometry_msgs/msg/PoseArray'))
    np.testing.assert_allclose(headings, yaws, atol=1e-12)


def test_markers_draw_the_start_and_end_poses():
    points, headings, poses = tour_fixture()
    array = tour_markers(points, headings, poses, header('map'), MARKER_TYPES, size=2.0,
                         start=(-1.0, 2.0, 0.5), end=(4.0, 4.0, -1.0))
    array = round_trip(array, 'visualization_msgs/msg/MarkerArray')
    arrows = {m.id: m for m in array.markers if m.ns == 'poses'}
    assert sorted(arrows) == [0, 1]
    for marker_id, (x, y, yaw) in ((0, (-1.0, 2.0, 0.5)), (1, (4.0, 4.0, -1.0))):
        pose = arrows[marker_id].pose
        assert (pose.position.x, pose.position.y) == (x, y)
        assert quaternion_to_yaw(pose.orientation) == pytest.approx(yaw, abs=1e-12)


def test_path_and_waypoints_carry_z():
    """A fourth pose column is each path pose's z; altitudes are the waypoints' z."""
    poses = np.array([[0.0, 0.0, 0.0, 5.0], [1.0, 0.0, 0.0, 5.5], [2.0, 0.0, 0.0, 6.0]])
    path = round_trip(poses_to_path(poses, header(), TYPES), 'nav_msgs/msg/Path')
    assert [p.pose.position.z for p in path.poses] == [5.0, 5.5, 6.0]
    waypoints = round_trip(waypoints_to_pose_array([[0.0, 0.0], [2.0, 0.0]], [0.0, 1.0],
                                                   header(), TYPES, altitudes=[5.0, 6.0]),
                           'geometry_msgs/msg/PoseArray')
    assert [p.position.z for p in waypoints.poses] == [5.0, 6.0]


@pytest.mark.parametrize('frame_id', ['', 'map', 'odom1', 'abcdefgh'])
@pytest.mark.parametrize('m', [0, 1, 2, 7])
@pytest.mark.parametrize('columns', [3, 4])
def test_serialized_path_and_waypoints_are_the_jazzy_cdr_of_the_messages(frame_id, m, columns):
    """The bytes equal the Jazzy typestore's CDR of the messages the adapters build."""
    poses = np.random.default_rng(m).uniform(-10.0, 10.0, (m, columns))
    stamp = header(frame_id, sec=-3, nanosec=999)
    assert path_to_cdr(poses, stamp) == STORE.serialize_cdr(
        poses_to_path(poses, stamp, TYPES), 'nav_msgs/msg/Path')
    altitudes = None if columns == 3 else poses[:, 3]
    assert pose_array_to_cdr(poses[:, :2], poses[:, 2], stamp, altitudes) == \
        STORE.serialize_cdr(waypoints_to_pose_array(poses[:, :2], poses[:, 2], stamp, TYPES,
                                                    altitudes), 'geometry_msgs/msg/PoseArray')


def test_rclpy_reads_the_serialized_path():
    """The real rclpy deserializes the bytes to the message its own classes build."""
    rclpy = import_rclpy()
    from nav_msgs.msg import Path
    from rclpy.serialization import deserialize_message
    from std_msgs.msg import Header

    assert rclpy is not None
    poses = np.random.default_rng(0).uniform(-5.0, 5.0, (1000, 3))
    stamp = Header(frame_id='odom')
    stamp.stamp.sec, stamp.stamp.nanosec = 7, 11
    message = deserialize_message(path_to_cdr(poses, stamp), Path)
    assert message == poses_to_path(poses, stamp, rclpy_message_types())


def test_bad_poses_are_refused_before_serializing():
    with pytest.raises(ValueError, match='poses'):
        path_to_cdr(np.zeros((3, 2)), header())
    with pytest.raises(ValueError, match='finite'):
        path_to_cdr(np.array([[0.0, 0.0, np.nan]]), header())
    with pytest.raises(ValueError, match='one heading per point'):
        pose_array_to_cdr(np.zeros((3, 2)), [0.0], header())


def test_a_large_tour_is_a_few_markers():
    """Beyond the labelled size: one heading LINE_LIST, no labels, a capped path line."""
    n = MAX_LABELLED_TARGETS + 1
    rng = np.random.default_rng(1)
    points = rng.uniform(-50.0, 50.0, (n, 2))
    headings = rng.uniform(0.0, 2.0 * math.pi, n)
    path = rng.uniform(-50.0, 50.0, (3 * (MAX_LINE_POINTS - 1) + 1, 3))
    array = tour_markers(points, headings, path, header(), MARKER_TYPES, size=2.0)
    by_ns = {}
    for marker in array.markers[1:]:
        by_ns.setdefault(marker.ns, []).append(marker)
    assert sorted(by_ns) == ['headings', 'path', 'targets']
    (segments,) = by_ns['headings']
    ends = np.array([(p.x, p.y) for p in segments.points]).reshape(n, 2, 2)
    assert np.allclose(ends[:, 0], points)
    assert np.allclose(ends[:, 1] - ends[:, 0],
                       2.0 * np.column_stack([np.cos(headings), np.sin(headings)]))
    (line,) = by_ns['path']
    kept = np.array([(p.x, p.y) for p in line.points])
    assert len(kept) == MAX_LINE_POINTS
    assert np.array_equal(kept[[0, -1]], path[[0, -1], :2])
    # Evenly picked from the path, in order.
    assert np.array_equal(kept, path[::3, :2])
