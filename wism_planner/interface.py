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
The node's ROS interface: every topic and service, declared once (no ROS import).

The node creates its subscriptions, publishers and services from :data:`ENDPOINTS`, and
the documentation's topic table is generated from it.
"""

from dataclasses import dataclass

#: The quality-of-service profiles the endpoints use, as the documentation names them.
QOS = {
    'input': 'reliable, volatile, depth 10 (what `ros2 topic pub` offers)',
    'latched': 'reliable, transient local, depth 1 (late subscribers get the last one)',
    'stream': 'reliable, volatile, depth 10',
    'service': '',
}


@dataclass(frozen=True)
class Endpoint:
    """One topic or service: its name, role ('sub', 'pub', 'srv'), type, QoS and meaning."""

    name: str
    role: str
    type_name: str
    qos: str
    description: str


ENDPOINTS = (
    Endpoint('targets', 'sub', 'geometry_msgs/msg/PoseArray', 'input',
             "Target set: x, y of each pose (z rides along: the waypoints keep it, the path's z "
             "is linear in arc length between targets, from the start pose's z on the first "
             "leg); with `use_target_headings` each orientation is the target's heading (± "
             '`heading_tolerance`).'),
    Endpoint('targets_polygon', 'sub', 'geometry_msgs/msg/PolygonStamped', 'input',
             "Target set: the polygon's vertices."),
    Endpoint('start', 'sub', 'geometry_msgs/msg/PoseStamped', 'input',
             "The vehicle's pose; with `use_start` the latest one (of `start` and `odom`) is "
             "where each plan starts, in the targets' frame (a pose in another frame: ERROR "
             '`rejected: the start pose is in frame ...`).'),
    Endpoint('odom', 'sub', 'nav_msgs/msg/Odometry', 'input',
             'The same, from odometry (its pose).'),
    Endpoint('end_pose', 'sub', 'geometry_msgs/msg/PoseStamped', 'input',
             'Where the path ends with `end` = `pose` (the latest one; same frame rule).'),
    Endpoint('path', 'pub', 'nav_msgs/msg/Path', 'latched',
             'The path: poses every `path_resolution` m, exactly through every target; from the '
             'start pose (else the first target) back to it (`end` closed), to the last target '
             '(open) or to the end pose; orientation = heading.'),
    Endpoint('waypoints', 'pub', 'geometry_msgs/msg/PoseArray', 'latched',
             'The targets in visiting order with their headings.'),
    Endpoint('markers', 'pub', 'visualization_msgs/msg/MarkerArray', 'latched',
             'For RViz: a DELETEALL, the targets (`targets`, a sphere list), their visiting '
             'order (`order`, text), the heading at each (`headings`, arrows), the path (`path`, '
             'a line strip) and the start and end poses (`poses`, arrows 0 and 1), sized by the '
             'turning radius; beyond 200 targets the headings are one line list and the order '
             'is not labelled.'),
    Endpoint('status', 'pub', 'diagnostic_msgs/msg/DiagnosticStatus', 'latched',
             'How each request ended, for a robot stack to wait on: level OK and message '
             '`planned` (WARN `planned (N warnings)` when the budget cut a phase), WARN '
             '`cancelled` / `cancelled: preempted by a newer target set` / `cancelled before '
             'planning`, ERROR `rejected: <reason>` (empty or non-finite set) or `failed: '
             "<error>`; `name` is the node's; `values`: `targets`, `frame_id`, `method`, "
             '`elapsed` (s), and for a plan `cost`, `lower_bound`, `gap`, `stop_reason` (numbers '
             'as text that reads back exactly).'),
    Endpoint('best_cost', 'pub', 'std_msgs/msg/Float64', 'stream',
             'The **true length** (m) of the best tour held so far: non-increasing, at most '
             "`cost_rate` Hz while planning, last the published path's length."),
    Endpoint('best_estimate', 'pub', 'std_msgs/msg/Float64', 'stream',
             "The EA's best surrogate estimate (m; lower-bound-like, usually below the true "
             'length).'),
    Endpoint('~/cancel', 'srv', 'std_srvs/srv/Trigger', 'service',
             'Stop the current run; nothing is published for it but its `status`.'),
)
