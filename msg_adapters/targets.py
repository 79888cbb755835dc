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


"""Target sets from ROS messages: PoseArray and PolygonStamped -> (points, frame_id)."""

import numpy as np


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
