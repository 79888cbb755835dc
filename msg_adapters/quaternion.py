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


"""Planar headings as ROS quaternions (rotation about z)."""

import math


def yaw_to_quaternion(yaw: float) -> tuple:
    """
    Return (x, y, z, w) of the unit quaternion for a rotation of ``yaw`` radians about z.

    The yaw is wrapped to [-pi, pi) first, so w >= 0 (one quaternion per heading).

    :raises ValueError: if ``yaw`` is not finite.
    """
    yaw = float(yaw)
    if not math.isfinite(yaw):
        raise ValueError(f'yaw must be finite; got {yaw!r}')
    half = 0.5 * (yaw - 2.0 * math.pi * math.floor((yaw + math.pi) / (2.0 * math.pi)))
    return 0.0, 0.0, math.sin(half), math.cos(half)


def quaternion_to_yaw(quaternion) -> float:
    """Return the rotation about z (radians, in [-pi, pi]) of a message with x, y, z, w."""
    q = quaternion
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))
