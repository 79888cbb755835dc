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


"""A tour as visualization_msgs/msg/MarkerArray for RViz: targets, order, headings, path."""

from dataclasses import dataclass, field
import math

import numpy as np

from .quaternion import yaw_to_quaternion

# Namespaces of the markers (RViz lists them under the MarkerArray display).
NAMESPACES = ('targets', 'order', 'headings', 'path', 'poses')
#: Up to this many targets each gets its order as text and a heading arrow; beyond, the
#: headings are one LINE_LIST and the order is left to the path (thousands of markers
#: took RViz and the publisher seconds).
MAX_LABELLED_TARGETS = 200
#: The path's LINE_STRIP holds at most this many of its poses (evenly picked, ends kept).
MAX_LINE_POINTS = 20000


@dataclass(frozen=True)
class MarkerTypes:
    """The message classes the marker adapter builds (rclpy's generated ones, or rosbags')."""

    Marker: type
    MarkerArray: type
    Point: type
    Pose: type
    Quaternion: type
    Vector3: type
    ColorRGBA: type
    Duration: type
    # Constructor fields rclpy fills by itself and rosbags needs given (texture,
    # mesh_file: sub-messages that stay empty).
    extra_fields: dict = field(default_factory=dict)


def rclpy_marker_types() -> MarkerTypes:
    """Return the marker message classes of a sourced ROS 2 installation."""
    from builtin_interfaces.msg import Duration
    from geometry_msgs.msg import Point, Pose, Quaternion, Vector3
    from std_msgs.msg import ColorRGBA
    from visualization_msgs.msg import Marker, MarkerArray

    return MarkerTypes(Marker=Marker, MarkerArray=MarkerArray, Point=Point, Pose=Pose,
                       Quaternion=Quaternion, Vector3=Vector3, ColorRGBA=ColorRGBA,
                       Duration=Duration)


def tour_markers(points, headings, path, header, types: MarkerTypes, size: float,
                 start=None, end=None):
    """
    Return a MarkerArray showing a tour.

    :param points: (N, 2) targets in visiting order (m).
    :param headings: (N,) headings at them (rad).
    :param path: (M, 3) sampled poses x, y, yaw of the tour (m, rad), or (M, 4) with z.
    :param size: the markers' scale in metres (e.g. the turning radius).
    :param start: the start pose (x, y, yaw) or None: a green arrow (``poses`` id 0).
    :param end: the end pose or None: a purple arrow (``poses`` id 1).

    The array starts with a DELETEALL, so the markers of an earlier tour go.  Beyond
    :data:`MAX_LABELLED_TARGETS` targets the headings are one LINE_LIST (a segment of
    ``size`` from each target) and no order labels are drawn.
    """
    if len(points) != len(headings):
        raise ValueError(f'markers need one heading per point; got {len(points)} points and '
                         f'{len(headings)} headings')
    size = float(size)
    if not (math.isfinite(size) and size > 0.0):
        raise ValueError(f'size must be a positive number of metres; got {size!r}')
    t = types
    forever = t.Duration(sec=0, nanosec=0)

    def marker(ns, marker_id, kind, pose, scale, color, **fields):
        return t.Marker(
            header=header, ns=ns, id=marker_id, type=kind, action=t.Marker.ADD, pose=pose,
            scale=t.Vector3(x=scale[0], y=scale[1], z=scale[2]),
            color=t.ColorRGBA(r=color[0], g=color[1], b=color[2], a=1.0), lifetime=forever,
            frame_locked=False, points=fields.get('points', []), colors=[],
            texture_resource='', uv_coordinates=[], text=fields.get('text', ''),
            mesh_resource='', mesh_use_embedded_materials=False, **t.extra_fields)

    def pose(x, y, yaw=0.0, z=0.0):
        qx, qy, qz, qw = yaw_to_quaternion(yaw)
        return t.Pose(position=t.Point(x=float(x), y=float(y), z=float(z)),
                      orientation=t.Quaternion(x=qx, y=qy, z=qz, w=qw))

    clear = marker('', 0, t.Marker.SPHERE, pose(0.0, 0.0), (1.0, 1.0, 1.0), (0.0, 0.0, 0.0))
    clear.action = t.Marker.DELETEALL
    markers = [clear]
    target_points = [t.Point(x=float(x), y=float(y), z=0.0) for x, y in points]
    markers.append(marker('targets', 0, t.Marker.SPHERE_LIST, pose(0.0, 0.0),
                          (0.3 * size,) * 3, (0.9, 0.2, 0.1), points=target_points))
    if len(points) <= MAX_LABELLED_TARGETS:
        for k, ((x, y), yaw) in enumerate(zip(points, headings)):
            markers.append(marker('order', k, t.Marker.TEXT_VIEW_FACING,
                                  pose(x, y, z=0.5 * size), (0.0, 0.0, 0.5 * size),
                                  (1.0, 1.0, 1.0), text=str(k)))
            markers.append(marker('headings', k, t.Marker.ARROW, pose(x, y, yaw),
                                  (size, 0.1 * size, 0.1 * size), (0.1, 0.6, 0.9)))
    else:
        segments = []
        for (x, y), yaw in zip(points, headings):
            segments += [t.Point(x=float(x), y=float(y), z=0.0),
                         t.Point(x=float(x + size * math.cos(yaw)),
                                 y=float(y + size * math.sin(yaw)), z=0.0)]
        markers.append(marker('headings', 0, t.Marker.LINE_LIST, pose(0.0, 0.0),
                              (0.05 * size, 0.0, 0.0), (0.1, 0.6, 0.9), points=segments))
    path = np.asarray(path, dtype=np.float64)
    if len(path) > MAX_LINE_POINTS:
        path = path[np.unique(np.linspace(0, len(path) - 1, MAX_LINE_POINTS).round()
                              .astype(np.int64))]
    line = [t.Point(x=float(row[0]), y=float(row[1]), z=float(row[3]) if len(row) > 3 else 0.0)
            for row in path]
    markers.append(marker('path', 0, t.Marker.LINE_STRIP, pose(0.0, 0.0),
                          (0.05 * size, 0.0, 0.0), (0.2, 0.8, 0.2), points=line))
    for marker_id, vehicle_pose, color in ((0, start, (0.1, 0.8, 0.1)), (1, end, (0.6, 0.2, 0.8))):
        if vehicle_pose is not None:
            x, y, yaw = vehicle_pose[:3]
            z = vehicle_pose[3] if len(vehicle_pose) > 3 else 0.0
            markers.append(marker('poses', marker_id, t.Marker.ARROW, pose(x, y, yaw, z),
                                  (2.0 * size, 0.2 * size, 0.2 * size), color))
    return t.MarkerArray(markers=markers)
