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


"""Target sets and poses from ROS messages: PoseArray, PolygonStamped, PoseStamped, Odometry."""

import numpy as np

from .quaternion import quaternion_to_yaw


def pose_array_to_points(msg) -> tuple:
    """
    Return (points, frame_id) of a geometry_msgs/msg/PoseArray.

    ``points`` is an (N, 2) float64 array of the poses' x, y in metres; orientations
    and z are ignored.
    """
    points = np.array([(p.position.x, p.position.y) for p in msg.poses], dtype=np.float64)
    return points.reshape(-1, 2), str(msg.header.frame_id)


def polygon_to_points(msg) -> tuple:
    """Return (points, frame_id) of a geometry_msgs/msg/PolygonStamped (float32 vertices)."""
    points = np.array([(p.x, p.y) for p in msg.polygon.points], dtype=np.float64)
    return points.reshape(-1, 2), str(msg.header.frame_id)


def pose_array_headings(msg) -> np.ndarray:
    """Return the (N,) yaws (rad) of a geometry_msgs/msg/PoseArray's orientations."""
    return np.array([quaternion_to_yaw(p.orientation) for p in msg.poses], dtype=np.float64)


def pose_array_altitudes(msg) -> np.ndarray:
    """Return the (N,) z (m) of a geometry_msgs/msg/PoseArray's positions."""
    return np.array([p.position.z for p in msg.poses], dtype=np.float64)


def _pose(pose) -> tuple:
    return (float(pose.position.x), float(pose.position.y), quaternion_to_yaw(pose.orientation),
            float(pose.position.z))


def pose_stamped_to_pose(msg) -> tuple:
    """Return ((x, y, yaw, z), frame_id) of a geometry_msgs/msg/PoseStamped."""
    return _pose(msg.pose), str(msg.header.frame_id)


def odometry_to_pose(msg) -> tuple:
    """Return ((x, y, yaw, z), frame_id) of a nav_msgs/msg/Odometry (its pose, not its twist)."""
    return _pose(msg.pose.pose), str(msg.header.frame_id)
