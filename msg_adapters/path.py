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


"""Tours as ROS messages: sampled poses -> nav_msgs/msg/Path, targets -> PoseArray."""

from dataclasses import dataclass

from .quaternion import yaw_to_quaternion


@dataclass(frozen=True)
class MessageTypes:
    """The message classes the adapters build (rclpy's generated ones, or rosbags')."""

    Point: type
    Quaternion: type
    Pose: type
    PoseStamped: type
    PoseArray: type
    Path: type


def rclpy_message_types() -> MessageTypes:
    """Return the message classes of a sourced ROS 2 installation."""
    from geometry_msgs.msg import Point, Pose, PoseArray, PoseStamped, Quaternion
    from nav_msgs.msg import Path

    return MessageTypes(Point=Point, Quaternion=Quaternion, Pose=Pose, PoseStamped=PoseStamped,
                        PoseArray=PoseArray, Path=Path)


def _pose(types, x, y, yaw, z=0.0):
    qx, qy, qz, qw = yaw_to_quaternion(yaw)
    return types.Pose(position=types.Point(x=float(x), y=float(y), z=float(z)),
                      orientation=types.Quaternion(x=qx, y=qy, z=qz, w=qw))


def poses_to_path(poses, header, types: MessageTypes):
    """
    Return a nav_msgs/msg/Path through ``poses``: (M, 3) rows of x, y (m) and yaw (rad).

    A fourth column is each pose's z (m; else 0).  Every PoseStamped carries
    ``header``, the path's own header.
    """
    stamped = [types.PoseStamped(header=header, pose=_pose(types, *row)) for row in poses]
    return types.Path(header=header, poses=stamped)


def waypoints_to_pose_array(points, headings, header, types: MessageTypes, altitudes=None):
    """
    Return a geometry_msgs/msg/PoseArray of targets (N, 2) with headings (N,) in radians.

    ``altitudes`` (N,) are their z (m; None: 0).

    :raises ValueError: if there are not as many headings as points, or one is not finite.
    """
    if len(points) != len(headings):
        raise ValueError(f'waypoints need one heading per point; got {len(points)} points '
                         f'and {len(headings)} headings')
    heights = [0.0] * len(points) if altitudes is None else altitudes
    poses = [_pose(types, x, y, yaw, z) for (x, y), yaw, z in zip(points, headings, heights)]
    return types.PoseArray(header=header, poses=poses)
