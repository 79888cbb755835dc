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
Tours as ROS messages: sampled poses -> nav_msgs/msg/Path, targets -> PoseArray.

Besides the message objects, :func:`path_to_cdr` and :func:`pose_array_to_cdr` write the
same messages serialized (CDR, little endian, what rclpy's ``Publisher.publish`` takes
as bytes) straight from numpy: a path of 92,000 poses in milliseconds, where building
its PoseStamped objects one by one takes seconds.
"""

from dataclasses import dataclass
import math
import struct

import numpy as np

from .quaternion import yaw_to_quaternion

# The CDR encapsulation header: plain CDR, little endian.
_CDR_LE = b'\x00\x01\x00\x00'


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


def _check_waypoints(points, headings):
    if len(points) != len(headings):
        raise ValueError(f'waypoints need one heading per point; got {len(points)} points '
                         f'and {len(headings)} headings')


def waypoints_to_pose_array(points, headings, header, types: MessageTypes, altitudes=None):
    """
    Return a geometry_msgs/msg/PoseArray of targets (N, 2) with headings (N,) in radians.

    ``altitudes`` (N,) are their z (m; None: 0).

    :raises ValueError: if there are not as many headings as points, or one is not finite.
    """
    _check_waypoints(points, headings)
    heights = [0.0] * len(points) if altitudes is None else altitudes
    poses = [_pose(types, x, y, yaw, z) for (x, y), yaw, z in zip(points, headings, heights)]
    return types.PoseArray(header=header, poses=poses)


def _pose_rows(poses) -> np.ndarray:
    """Return (M, 7) rows of position x, y, z and quaternion x, y, z, w of x, y, yaw[, z]."""
    poses = np.asarray(poses, dtype=np.float64)
    if poses.ndim != 2 or poses.shape[1] not in (3, 4):
        raise ValueError(f'poses must be (M, 3) or (M, 4) rows; got shape {poses.shape}')
    if not np.all(np.isfinite(poses)):
        raise ValueError('poses must be finite')
    yaw = poses[:, 2]
    # yaw_to_quaternion's convention: yaw wrapped to [-pi, pi), so w >= 0.
    half = 0.5 * (yaw - 2.0 * math.pi * np.floor((yaw + math.pi) / (2.0 * math.pi)))
    rows = np.zeros((len(poses), 7))
    rows[:, 0:2] = poses[:, 0:2]
    if poses.shape[1] > 3:
        rows[:, 2] = poses[:, 3]
    rows[:, 5] = np.sin(half)
    rows[:, 6] = np.cos(half)
    return rows


def _header_cdr(header) -> bytes:
    """Return std_msgs/Header in CDR (it starts 4-aligned: int32 sec, uint32 nanosec)."""
    frame = header.frame_id.encode() + b'\x00'
    return struct.pack('<iII', header.stamp.sec, header.stamp.nanosec, len(frame)) + frame


def _sequence_cdr(header, rows, stamped) -> bytes:
    """Serialize header + a sequence of Pose (``stamped``: PoseStamped, each with header)."""
    head = _header_cdr(header)
    data = bytearray(head)
    data += b'\x00' * (-len(data) % 4)
    data += struct.pack('<I', len(rows))
    # Each element: [its header, padding to 8] then 7 doubles; the elements after the
    # first all start 8-aligned, so they share one layout.
    prefix = head if stamped else b''
    if len(rows):
        data += prefix
        data += b'\x00' * (-len(data) % 8)
        data += rows[0].tobytes()
    if len(rows) > 1:
        size = len(prefix) + (-len(prefix) % 8)
        records = np.zeros((len(rows) - 1, size + 56), dtype=np.uint8)
        records[:, :len(prefix)] = np.frombuffer(prefix, dtype=np.uint8)
        records[:, size:].view(np.float64)[:] = rows[1:]
        data += records.tobytes()
    return _CDR_LE + bytes(data)


def path_to_cdr(poses, header) -> bytes:
    """
    Return the serialized nav_msgs/msg/Path that :func:`poses_to_path` builds.

    ``poses`` (M, 3) rows x, y (m), yaw (rad), or (M, 4) with z; ``header`` a
    std_msgs/Header (stamp and frame_id), every PoseStamped's too.
    """
    return _sequence_cdr(header, _pose_rows(poses), stamped=True)


def pose_array_to_cdr(points, headings, header, altitudes=None) -> bytes:
    """Return the serialized geometry_msgs/msg/PoseArray of :func:`waypoints_to_pose_array`."""
    _check_waypoints(points, headings)
    points = np.asarray(points, dtype=np.float64).reshape(len(headings), 2)
    columns = [points, np.asarray(headings, dtype=np.float64)[:, None]]
    if altitudes is not None:
        columns.append(np.asarray(altitudes, dtype=np.float64)[:, None])
    return _sequence_cdr(header, _pose_rows(np.hstack(columns)), stamped=False)
