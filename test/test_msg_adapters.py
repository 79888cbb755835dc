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

from msg_adapters import (MessageTypes, polygon_to_points, pose_array_to_points, poses_to_path,
                          quaternion_to_yaw, waypoints_to_pose_array, yaw_to_quaternion)
import numpy as np
import pytest
from rosbags.typesys import get_typestore, Stores
from wism_planner.dtp import solve_dtp, tour_poses

STORE = get_typestore(Stores.ROS2_JAZZY)
T = STORE.types
TYPES = MessageTypes(
    Point=T['geometry_msgs/msg/Point'], Quaternion=T['geometry_msgs/msg/Quaternion'],
    Pose=T['geometry_msgs/msg/Pose'], PoseStamped=T['geometry_msgs/msg/PoseStamped'],
    PoseArray=T['geometry_msgs/msg/PoseArray'], Path=T['nav_msgs/msg/Path'])


def header(frame_id='map', sec=12, nanosec=34):
    stamp = T['builtin_interfaces/msg/Time'](sec=sec, nanosec=nanosec)
    return T['std_msgs/msg/Header'](stamp=stamp, frame_id=frame_id)


def round_trip(msg, typename):
    """CDR-serialize and deserialize with the Jazzy definitions, as on the wire."""
    return STORE.deserialize_cdr(STORE.serialize_cdr(msg, typename), typename)


@pytest.mark.parametrize('yaw', [0.0, 0.3, -2.0, math.pi, 7.5])
def test_yaw_quaternion_round_trip(yaw):
    """Yaw -> unit quaternion about z -> the same yaw (mod 2 pi)."""
    x, y, z, w = yaw_to_quaternion(yaw)
    assert (x, y) == (0.0, 0.0)
    assert math.isclose(z * z + w * w, 1.0, rel_tol=1e-12)
    back = quaternion_to_yaw(T['geometry_msgs/msg/Quaternion'](x=x, y=y, z=z, w=w))
    assert math.isclose(math.cos(back - yaw), 1.0, abs_tol=1e-12)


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
