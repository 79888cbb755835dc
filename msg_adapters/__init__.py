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
Conversions between ROS 2 messages and numpy arrays; no planning logic.

Only attribute access and keyword constructors are used, so the adapters work with
rclpy's generated message classes and with the rosbags Jazzy typestore alike.
"""

from .markers import MarkerTypes, rclpy_marker_types, tour_markers
from .path import (MessageTypes, path_to_cdr, pose_array_to_cdr, poses_to_path,
                   rclpy_message_types, waypoints_to_pose_array)
from .quaternion import quaternion_to_yaw, yaw_to_quaternion
from .status import plan_status, rclpy_status_types, StatusTypes
from .targets import (odometry_to_pose, polygon_to_points, pose_array_altitudes,
                      pose_array_headings, pose_array_to_points, pose_stamped_to_pose)

__all__ = [
    'MarkerTypes',
    'MessageTypes',
    'odometry_to_pose',
    'path_to_cdr',
    'plan_status',
    'polygon_to_points',
    'pose_array_to_cdr',
    'pose_array_altitudes',
    'pose_array_headings',
    'pose_array_to_points',
    'pose_stamped_to_pose',
    'poses_to_path',
    'quaternion_to_yaw',
    'rclpy_marker_types',
    'rclpy_message_types',
    'rclpy_status_types',
    'StatusTypes',
    'tour_markers',
    'waypoints_to_pose_array',
    'yaw_to_quaternion',
]
