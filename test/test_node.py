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


"""The rclpy node, in-process with a private Context; skipped where ROS is not sourced."""

import math
import time

import pytest

rclpy = pytest.importorskip('rclpy')

from geometry_msgs.msg import Point32, PolygonStamped, Pose, PoseArray  # noqa: E402, I100
from nav_msgs.msg import Path  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402
from std_msgs.msg import Float64  # noqa: E402
from std_srvs.srv import Trigger  # noqa: E402

from wism_planner.node import LATCHED, WismPlannerNode  # noqa: E402

TARGETS = [(0.0, 0.0), (3.0, 1.5), (-2.0, 4.0), (1.0, -3.0), (4.0, 4.0), (-3.0, -1.0)]


@pytest.fixture
def ros():
    """Yield (node, client, executor, inbox) on a private Context; tear all down after."""
    context = rclpy.context.Context()
    rclpy.init(context=context)
    # An integer for a double parameter, as `time_limit: 1` in a YAML file would be.
    node = WismPlannerNode(context=context,
                           parameter_overrides=[Parameter('time_limit', value=1),
                                                Parameter('seed', value=3)])
    client = rclpy.create_node('wism_planner_test_client', context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    executor.add_node(client)
    inbox = {'path': [], 'waypoints': [], 'best_cost': []}
    client.create_subscription(Path, 'path', inbox['path'].append, LATCHED)
    client.create_subscription(PoseArray, 'waypoints', inbox['waypoints'].append, LATCHED)
    client.create_subscription(Float64, 'best_cost', inbox['best_cost'].append, 10)
    yield node, client, executor, inbox
    node.shutdown()
    executor.shutdown()
    node.destroy_node()
    client.destroy_node()
    rclpy.shutdown(context=context)


def spin_until(executor, predicate, timeout):
    deadline = time.monotonic() + timeout
    while not predicate() and time.monotonic() < deadline:
        executor.spin_once(timeout_sec=0.05)
    return predicate()


def pose_array(points, frame_id='map'):
    msg = PoseArray()
    msg.header.frame_id = frame_id
    for x, y in points:
        pose = Pose()
        pose.position.x, pose.position.y = x, y
        msg.poses.append(pose)
    return msg


def publish_when_matched(executor, publisher, msg):
    assert spin_until(executor, lambda: publisher.get_subscription_count() > 0, 10.0)
    publisher.publish(msg)


def test_integer_override_becomes_a_double(ros):
    """`time_limit: 1` is accepted at start-up and stored as 1.0."""
    node, _, _, _ = ros
    value = node.get_parameter('time_limit')
    assert value.type_ == Parameter.Type.DOUBLE and value.value == 1.0


def test_targets_give_a_latched_path_waypoints_and_costs(ros):
    """A PoseArray yields a Path through every target, waypoints and a final cost."""
    node, client, executor, inbox = ros
    publisher = client.create_publisher(PoseArray, 'targets', 10)
    publish_when_matched(executor, publisher, pose_array(TARGETS, 'odom'))
    # The first plan waits for the kernels: a cold numba compile can take a minute.
    assert spin_until(executor, lambda: inbox['path'] and inbox['waypoints'], 180.0)
    path = inbox['path'][-1]
    assert path.header.frame_id == 'odom'
    assert all(p.header == path.header for p in path.poses)
    first, last = path.poses[0].pose.position, path.poses[-1].pose.position
    assert (first.x, first.y) == pytest.approx(TARGETS[0]) and \
        (last.x, last.y) == pytest.approx(TARGETS[0])
    for x, y in TARGETS:
        assert min(math.hypot(p.pose.position.x - x, p.pose.position.y - y)
                   for p in path.poses) < 1e-6
    for p in path.poses:
        q = p.pose.orientation
        assert q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w == pytest.approx(1.0)
    assert len(inbox['waypoints'][-1].poses) == len(TARGETS)
    length = sum(math.hypot(b.pose.position.x - a.pose.position.x,
                            b.pose.position.y - a.pose.position.y)
                 for a, b in zip(path.poses, path.poses[1:]))
    # Estimates stream first; the last cost is the published tour's true length.
    assert spin_until(executor, lambda: inbox['best_cost'] and
                      abs(inbox['best_cost'][-1].data - length) < 0.02 * length, 5.0)


def test_polygon_input_parameter_change_preemption_and_cancel(ros):
    """Polygons plan too; parameters change mid-run; a new set preempts; cancel answers."""
    node, client, executor, inbox = ros
    assert node.set_parameters([Parameter('time_limit', value=20)])[0].successful
    rejected = node.set_parameters([Parameter('elite_size', value=500)])[0]
    assert not rejected.successful and 'elite_size' in rejected.reason
    assert not node.set_parameters([Parameter('model_path', value='x.npz')])[0].successful
    polygons = client.create_publisher(PolygonStamped, 'targets_polygon', 10)
    msg = PolygonStamped()
    msg.header.frame_id = 'map'
    msg.polygon.points = [Point32(x=float(x + 7 * k), y=float(y), z=0.0)
                          for k in range(8) for x, y in TARGETS]
    publish_when_matched(executor, polygons, msg)
    cancel = client.create_client(Trigger, '/wism_planner/cancel')
    assert cancel.wait_for_service(timeout_sec=10.0)
    assert spin_until(executor, lambda: inbox['best_cost'], 180.0)
    future = cancel.call_async(Trigger.Request())
    assert spin_until(executor, future.done, 5.0)
    assert future.result().success
    assert not spin_until(executor, lambda: inbox['path'], 1.0)
    assert node.set_parameters([Parameter('time_limit', value=0.5)])[0].successful
    targets = client.create_publisher(PoseArray, 'targets', 10)
    publish_when_matched(executor, targets, pose_array(TARGETS))
    assert spin_until(executor, lambda: inbox['path'], 30.0)
    assert len(inbox['path']) == 1
