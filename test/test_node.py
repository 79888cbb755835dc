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
The node under the real rclpy (Fast DDS), on a private Context and domain.

A probe node publishes target sets, calls ``~/cancel`` and reads every output and the
node's own log records on ``/rosout``, as a robot stack and ``ros2 topic echo`` would.
"""

import math
import os
from pathlib import Path as FilePath
import signal
import subprocess
import sys
import threading
import time

import numpy as np
import pytest
from support import child_processes, import_rclpy, planned_warnings, private_domain_id

rclpy = import_rclpy()

from diagnostic_msgs.msg import DiagnosticStatus  # noqa: E402, I100
from geometry_msgs.msg import Point32, PolygonStamped, Pose, PoseArray  # noqa: E402
from msg_adapters import quaternion_to_yaw  # noqa: E402
from nav_msgs.msg import Odometry, Path  # noqa: E402
from rcl_interfaces.msg import Log  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402
from rclpy.qos import (DurabilityPolicy, HistoryPolicy, QoSProfile,  # noqa: E402
                       ReliabilityPolicy)
from std_msgs.msg import Float64  # noqa: E402
from std_srvs.srv import Trigger  # noqa: E402
from visualization_msgs.msg import Marker, MarkerArray  # noqa: E402

from wism_planner.dubins import dubins_length  # noqa: E402
from wism_planner.instances import random_instance  # noqa: E402
from wism_planner.node import LATCHED, WismPlannerNode  # noqa: E402

TARGETS = [(0.0, 0.0), (3.0, 1.5), (-2.0, 4.0), (1.0, -3.0), (4.0, 4.0), (-3.0, -1.0)]
# /rosout keeps the last records for late joiners (Jazzy's rosout profile).
ROSOUT = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1000,
                    reliability=ReliabilityPolicy.RELIABLE,
                    durability=DurabilityPolicy.TRANSIENT_LOCAL)
CONFIG = FilePath(__file__).resolve().parent.parent / 'config' / 'wism_planner.yaml'


class Probe:
    """A client node: publishes targets, records every output with its arrival time."""

    def __init__(self, context, planner=None):
        self.node = rclpy.create_node('wism_planner_probe', context=context)
        self.executor = SingleThreadedExecutor(context=context)
        for node in (planner, self.node):
            if node is not None:
                self.executor.add_node(node)
        self.inbox = self.subscribe()
        self.logs = []
        self.node.create_subscription(Log, '/rosout', self._on_log, ROSOUT)
        self.targets = self.node.create_publisher(PoseArray, 'targets', 10)
        self.polygons = self.node.create_publisher(PolygonStamped, 'targets_polygon', 10)
        self.cancel_client = self.node.create_client(Trigger, '/wism_planner/cancel')

    def subscribe(self) -> dict:
        """Subscribe to every output; returns the inbox of (arrival time, message) lists."""
        inbox = {name: [] for name in ('path', 'waypoints', 'markers', 'best_cost',
                                       'best_estimate', 'status')}

        def keep(name):
            return lambda msg: inbox[name].append((time.monotonic(), msg))

        self.node.create_subscription(Path, 'path', keep('path'), LATCHED)
        self.node.create_subscription(PoseArray, 'waypoints', keep('waypoints'), LATCHED)
        self.node.create_subscription(MarkerArray, 'markers', keep('markers'), LATCHED)
        self.node.create_subscription(DiagnosticStatus, 'status', keep('status'), LATCHED)
        self.node.create_subscription(Float64, 'best_cost', keep('best_cost'), 10)
        self.node.create_subscription(Float64, 'best_estimate', keep('best_estimate'), 10)
        return inbox

    def _on_log(self, msg):
        if msg.name == 'wism_planner':
            self.logs.append(msg)

    def spin_until(self, predicate, timeout) -> bool:
        deadline = time.monotonic() + timeout
        while not predicate() and time.monotonic() < deadline:
            self.executor.spin_once(timeout_sec=0.02)
        return bool(predicate())

    def spin_for(self, seconds):
        self.spin_until(lambda: False, seconds)

    def messages(self, level, text='') -> list:
        """Return the planner's log lines at ``level`` (rcl_interfaces/msg/Log) with text."""
        return [m.msg for m in self.logs if m.level == level and text in m.msg]

    def wait_ready(self, timeout=180.0):
        # A cold numba cache compiles the kernels first (tens of seconds).
        assert self.spin_until(lambda: self.messages(Log.INFO, 'ready'), timeout)

    def publish(self, points, frame_id='map', polygon=False) -> float:
        """Publish a target set once the planner listens; returns the publication time."""
        publisher = self.polygons if polygon else self.targets
        assert self.spin_until(lambda: publisher.get_subscription_count() > 0, 20.0)
        if polygon:
            msg = PolygonStamped()
            msg.header.frame_id = frame_id
            msg.polygon.points = [Point32(x=float(x), y=float(y), z=0.0) for x, y in points]
        else:
            msg = PoseArray()
            msg.header.frame_id = frame_id
            for x, y in points:
                pose = Pose()
                pose.position.x, pose.position.y = float(x), float(y)
                msg.poses.append(pose)
        publisher.publish(msg)
        return time.monotonic()

    def next_path(self, count, timeout=60.0):
        """Wait for the ``count``-th path and its waypoints; return (time, path, waypoints)."""
        inbox = self.inbox
        assert self.spin_until(lambda: len(inbox['path']) >= count and
                               len(inbox['waypoints']) >= count and
                               len(inbox['markers']) >= count, timeout)
        t_path, path = inbox['path'][count - 1]
        return t_path, path, inbox['waypoints'][count - 1][1]

    def cancel(self):
        assert self.cancel_client.wait_for_service(timeout_sec=10.0)
        future = self.cancel_client.call_async(Trigger.Request())
        assert self.spin_until(future.done, 10.0)
        return future.result()

    def destroy(self):
        self.executor.shutdown()
        self.node.destroy_node()


@pytest.fixture
def ros():
    """Return make(**parameters) -> (planner, probe) on a fresh private Context."""
    made = []

    def make(**parameters):
        context = rclpy.context.Context()
        rclpy.init(context=context, domain_id=private_domain_id())
        planner = WismPlannerNode(context=context, parameter_overrides=[
            Parameter(name, value=value) for name, value in parameters.items()])
        probe = Probe(context, planner)
        made.append((context, planner, probe))
        return planner, probe

    yield make
    for context, planner, probe in made:
        planner.shutdown()
        probe.destroy()
        planner.destroy_node()
        rclpy.shutdown(context=context)


def pose_xy_yaw(pose):
    return pose.position.x, pose.position.y, quaternion_to_yaw(pose.orientation)


def closed_dubins_length(waypoints, turning_radius):
    """Return the closed tour's length through the waypoints' poses (checked on OMPL)."""
    poses = [pose_xy_yaw(p) for p in waypoints.poses]
    return sum(dubins_length(a, b, turning_radius) for a, b in zip(poses, poses[1:] + poses[:1]))


def assert_path_through(path, waypoints, targets, frame_id):
    """Check the path: closed, in the frame, through every target, unit quaternions."""
    assert path.header.frame_id == frame_id == waypoints.header.frame_id
    assert all(p.header == path.header for p in path.poses)
    xy = np.array([(p.pose.position.x, p.pose.position.y) for p in path.poses])
    for x, y in targets:
        assert np.min(np.hypot(xy[:, 0] - x, xy[:, 1] - y)) < 1e-9
    np.testing.assert_allclose(xy[0], xy[-1], atol=1e-9)
    for p in list(path.poses) + [None]:
        q = p.pose.orientation if p is not None else waypoints.poses[0].orientation
        assert q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w == pytest.approx(1.0)
        assert q.w >= 0.0
    visited = sorted((p.position.x, p.position.y) for p in waypoints.poses)
    assert visited == sorted(map(tuple, np.asarray(targets, dtype=float).tolist()))


def test_integer_override_becomes_a_double(ros):
    """`time_limit: 1` is accepted at start-up and stored as 1.0."""
    planner, _ = ros(time_limit=1, seed=3)
    value = planner.get_parameter('time_limit')
    assert value.type_ == Parameter.Type.DOUBLE and value.value == 1.0


def test_a_target_set_gives_latched_outputs_through_every_target(ros):
    """Path, waypoints and markers through every target; best_cost falls to their length."""
    planner, probe = ros(time_limit=1, seed=3)
    probe.wait_ready()
    t_published = probe.publish(TARGETS, 'odom')
    t_path, path, waypoints = probe.next_path(1)
    # The budget is the whole time from receipt to publication (warm kernels).
    assert t_path - t_published <= 1.0 + 0.3
    assert_path_through(path, waypoints, TARGETS, 'odom')
    length = closed_dubins_length(waypoints, 1.0)
    polyline = sum(math.hypot(b.pose.position.x - a.pose.position.x,
                              b.pose.position.y - a.pose.position.y)
                   for a, b in zip(path.poses, path.poses[1:]))
    assert length - 0.01 * length <= polyline <= length + 1e-9
    # best_cost is the true length of the best tour so far: it never rises and ends at
    # the published tour's.
    assert probe.spin_until(lambda: probe.inbox['best_cost'] and math.isclose(
        probe.inbox['best_cost'][-1][1].data, length, rel_tol=1e-9), 5.0)
    costs = [msg.data for _, msg in probe.inbox['best_cost']]
    assert all(b <= a for a, b in zip(costs, costs[1:]))
    # Markers: a DELETEALL, the targets, their order as text, a heading arrow each, the path.
    markers = probe.inbox['markers'][0][1].markers
    assert markers[0].action == Marker.DELETEALL
    by_ns = {}
    for marker in markers[1:]:
        assert marker.header.frame_id == 'odom' and marker.action == Marker.ADD
        by_ns.setdefault(marker.ns, []).append(marker)
    (spheres,) = by_ns['targets']
    assert sorted((p.x, p.y) for p in spheres.points) == sorted(TARGETS)
    order = sorted(by_ns['order'], key=lambda m: int(m.text))
    assert [m.text for m in order] == [str(k) for k in range(len(TARGETS))]
    for text, arrow, pose in zip(order, by_ns['headings'], waypoints.poses):
        assert (text.pose.position.x, text.pose.position.y) == (pose.position.x,
                                                                pose.position.y)
        assert pose_xy_yaw(arrow.pose) == pytest.approx(pose_xy_yaw(pose))
    (line,) = by_ns['path']
    assert len(line.points) == len(path.poses)
    # A late subscriber gets the latched tour.
    late = probe.subscribe()
    assert probe.spin_until(lambda: all(late[name] for name in ('path', 'waypoints',
                                                                'markers')), 10.0)
    assert late['path'][0][1] == path and late['waypoints'][0][1] == waypoints


def test_bad_input_is_logged_and_the_node_keeps_planning(ros):
    """Empty, NaN, duplicated, tight, huge: ERROR or WARN on /rosout, then the next set."""
    planner, probe = ros(time_limit=0.5, seed=1)
    probe.wait_ready()
    probe.publish([])
    assert probe.spin_until(lambda: probe.messages(Log.ERROR, 'empty'), 10.0)
    nan_set = [(0.0, 0.0), (1.0, 2.0), (math.nan, 1.0), (3.0, 3.0)]
    probe.publish(nan_set)
    assert probe.spin_until(lambda: probe.messages(Log.ERROR, 'point 2'), 10.0)
    # A robot stack waiting on the status topic learns of both rejections.
    assert probe.spin_until(lambda: len(probe.inbox['status']) >= 2, 10.0)
    empty, nan = (msg for _, msg in probe.inbox['status'][:2])
    assert empty.level == nan.level == DiagnosticStatus.ERROR
    assert empty.message.startswith('rejected: ') and 'point 2' in nan.message
    # Duplicates: merged with a warning, both visited.
    duplicated = TARGETS + [TARGETS[2]]
    probe.publish(duplicated)
    _, path, waypoints = probe.next_path(1)
    assert probe.spin_until(lambda: probe.messages(Log.WARN, 'duplicates target 2'), 5.0)
    assert len(waypoints.poses) == len(duplicated)
    assert_path_through(path, waypoints, duplicated, 'map')
    # Too many targets for the budget: a warning and still a tour, within the budget.
    crowd = random_instance(400, 1.0, seed=2)
    t_published = probe.publish(crowd)
    t_path, path, waypoints = probe.next_path(2)
    assert probe.spin_until(lambda: probe.messages(Log.WARN, 'tight budget'), 5.0)
    assert_path_through(path, waypoints, crowd, 'map')
    assert t_path - t_published < 0.5 + 5.0
    # Targets a million metres apart: the path is capped at max_path_poses, with a warning.
    far = random_instance(30, 1.0, seed=3) * 2e5
    probe.publish(far)
    _, path, waypoints = probe.next_path(3)
    assert probe.spin_until(lambda: probe.messages(Log.WARN, 'max_path_poses'), 5.0)
    assert len(path.poses) <= planner.get_parameter('max_path_poses').value
    assert_path_through(path, waypoints, far, 'map')
    # And the node goes on: a plain set is planned.
    probe.publish(TARGETS)
    _, path, waypoints = probe.next_path(4)
    assert_path_through(path, waypoints, TARGETS, 'map')

    def last_status():
        return {kv.key: kv.value for kv in probe.inbox['status'][-1][1].values}

    assert probe.spin_until(lambda: last_status()['targets'] == str(len(TARGETS)), 5.0)
    planned = probe.inbox['status'][-1][1]
    assert planned.level == (DiagnosticStatus.WARN if planned_warnings(planned.message)
                             else DiagnosticStatus.OK)
    values = last_status()
    assert values['frame_id'] == 'map'
    assert float(values['cost']) == pytest.approx(
        closed_dubins_length(waypoints, planner.get_parameter('turning_radius').value),
        rel=1e-6)
    assert float(values['lower_bound']) <= float(values['cost'])
    assert not probe.messages(Log.FATAL)


def test_a_new_set_preempts_and_a_parameter_change_applies_to_the_next_run(ros):
    """Mid-run: time_limit changes the next run only; a new set cuts the running one."""
    planner, probe = ros(time_limit=20.0, seed=1)
    probe.wait_ready()
    probe.publish(random_instance(100, 1.0, seed=4))
    assert probe.spin_until(lambda: probe.inbox['best_cost'], 10.0)
    assert planner.set_parameters([Parameter('time_limit', value=0.5)])[0].successful
    assert planner.get_parameter('time_limit').value == 0.5
    # The running plan keeps its own 20 s budget.
    probe.spin_for(1.0)
    assert not probe.inbox['path']
    t_published = probe.publish(TARGETS)
    t_path, path, waypoints = probe.next_path(1)
    assert t_path - t_published < 0.5 + 1.0
    assert_path_through(path, waypoints, TARGETS, 'map')
    assert probe.spin_until(lambda: probe.messages(Log.INFO, 'cancelled'), 5.0)
    assert probe.spin_until(lambda: probe.messages(Log.INFO, f'planning {len(TARGETS)} targets'),
                            5.0)
    assert probe.messages(Log.INFO, f'planning {len(TARGETS)} targets')[0].count(
        'time_limit 0.5 s') == 1
    # The preempted set never comes.
    probe.spin_for(1.0)
    assert len(probe.inbox['path']) == 1


@pytest.mark.parametrize('options', [{'threads': 1}, {'threads': 2},
                                     {'method': 'wiris-ea', 'fitness_threads': 2}],
                         ids=['awism-ea', 'awism-ea-2-threads', 'wiris-ea-2-threads'])
def test_cancel_mid_run_publishes_nothing(ros, options):
    """~/cancel stops a running plan: success, no path; a second cancel has nothing."""
    planner, probe = ros(time_limit=20.0, **options)
    probe.wait_ready()
    probe.publish(random_instance(100, 1.0, seed=6))
    assert probe.spin_until(lambda: probe.inbox['best_cost'], 10.0)
    # Both search threads run now (numba releases the GIL): parameters still answer.
    probe.spin_for(1.0)
    t0 = time.monotonic()
    assert planner.set_parameters([Parameter('cost_rate', value=5.0)])[0].successful
    assert time.monotonic() - t0 < 0.5
    t0 = time.monotonic()
    result = probe.cancel()
    assert result.success
    assert probe.spin_until(lambda: probe.messages(Log.INFO, 'cancelled'), 5.0)
    assert time.monotonic() - t0 < 1.0
    probe.spin_for(1.5)
    assert not probe.inbox['path'] and not probe.inbox['waypoints']
    (_, status), = probe.inbox['status']
    assert status.level == DiagnosticStatus.WARN and status.message == 'cancelled'
    result = probe.cancel()
    assert not result.success and result.message == 'nothing to cancel'


def test_the_frame_comes_from_the_input_or_the_parameter(ros):
    """A polygon without a frame is planned in the frame_id parameter's frame."""
    planner, probe = ros(time_limit=0.3)
    assert planner.set_parameters([Parameter('frame_id', value='world')])[0].successful
    probe.wait_ready()
    probe.publish(TARGETS, frame_id='', polygon=True)
    _, path, waypoints = probe.next_path(1)
    assert_path_through(path, waypoints, TARGETS, 'world')
    probe.publish(TARGETS, frame_id='odom', polygon=True)
    _, path, waypoints = probe.next_path(2)
    assert_path_through(path, waypoints, TARGETS, 'odom')


def test_shutdown_mid_run_ends_the_worker_and_every_child(ros):
    """shutdown() during a large plan returns promptly; no thread or LKH child is left."""
    planner, probe = ros(time_limit=30.0, method='mwism-ea')
    probe.wait_ready()
    probe.publish(random_instance(2000, 1.0, seed=7))
    # LKH's tour, which seeds the EA, comes from a child process.
    assert probe.spin_until(lambda: child_processes(), 20.0)
    t0 = time.monotonic()
    planner.shutdown()
    assert time.monotonic() - t0 < 2.0
    assert not any(t.name == 'wism_planner' for t in threading.enumerate())
    deadline = time.monotonic() + 2.0
    while child_processes() and time.monotonic() < deadline:
        time.sleep(0.01)
    assert child_processes() == []
    assert not probe.inbox['path']


def test_a_fresh_process_answers_within_the_budget_once_ready():
    """
    The node as `ros2 run` starts it, with the parameter file, in a process of its own.

    Once it logs "ready", the first path comes within time_limit + 0.3 s of the
    publication (every kernel on the way was loaded in the warm-up; test_warm_up checks
    that nothing compiles after it, from whatever cache); SIGINT ends it cleanly.
    """
    domain = private_domain_id()
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain))
    node = subprocess.Popen(
        [sys.executable, '-m', 'wism_planner.node', '--ros-args', '--params-file',
         str(CONFIG), '-p', 'time_limit:=1.0', '-p', 'seed:=2'],
        env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    context = rclpy.context.Context()
    rclpy.init(context=context, domain_id=domain)
    probe = Probe(context)
    try:
        probe.wait_ready(240.0)
        targets = random_instance(25, 1.0, seed=8)
        t_published = probe.publish(targets)
        t_path, path, waypoints = probe.next_path(1, timeout=30.0)
        assert t_path - t_published <= 1.0 + 0.3
        assert_path_through(path, waypoints, targets, 'map')
    finally:
        probe.destroy()
        rclpy.shutdown(context=context)
        node.send_signal(signal.SIGINT)
        try:
            output, _ = node.communicate(timeout=20.0)
        except subprocess.TimeoutExpired:
            node.kill()
            output, _ = node.communicate()
    assert node.returncode == 0, output
    assert 'Traceback' not in output


def stamped(x, y, yaw, frame_id='map'):
    """Return a geometry_msgs/PoseStamped at (x, y) heading yaw."""
    from geometry_msgs.msg import PoseStamped
    from msg_adapters import yaw_to_quaternion

    msg = PoseStamped()
    msg.header.frame_id = frame_id
    msg.pose.position.x, msg.pose.position.y = float(x), float(y)
    (msg.pose.orientation.x, msg.pose.orientation.y, msg.pose.orientation.z,
     msg.pose.orientation.w) = yaw_to_quaternion(yaw)
    return msg


def test_a_set_waits_for_the_start_pose_and_the_path_starts_there(ros):
    """use_start: WARN 'waiting' until a start pose arrives; the path runs from it, open."""
    from geometry_msgs.msg import PoseStamped

    planner, probe = ros(time_limit=0.5, seed=1, use_start=True, end='open')
    starts = probe.node.create_publisher(PoseStamped, 'start', 10)
    probe.wait_ready()
    probe.publish(TARGETS)
    assert probe.spin_until(lambda: any('waiting for a start pose' in msg.message
                                        for _, msg in probe.inbox['status']), 10.0)
    assert probe.inbox['status'][-1][1].level == DiagnosticStatus.WARN
    assert not probe.inbox['path']
    assert probe.spin_until(lambda: probe.messages(Log.WARN, 'waiting for the first start pose'),
                            5.0)
    assert probe.spin_until(lambda: starts.get_subscription_count() > 0, 20.0)
    starts.publish(stamped(-5.0, 1.0, 0.5))
    _, path, waypoints = probe.next_path(1)
    first, last = path.poses[0].pose, path.poses[-1].pose
    assert pose_xy_yaw(first) == pytest.approx((-5.0, 1.0, 0.5), abs=1e-9)
    assert pose_xy_yaw(last) == pytest.approx(pose_xy_yaw(waypoints.poses[-1]), abs=1e-6)
    poses = [(-5.0, 1.0, 0.5)] + [pose_xy_yaw(p) for p in waypoints.poses]
    length = sum(dubins_length(a, b, 1.0) for a, b in zip(poses, poses[1:]))
    assert probe.spin_until(lambda: probe.inbox['status'][-1][1].level == DiagnosticStatus.OK,
                            5.0)
    values = {v.key: v.value for v in probe.inbox['status'][-1][1].values}
    assert float(values['cost']) == pytest.approx(length, rel=1e-9)
    arrows = [m for m in probe.inbox['markers'][0][1].markers if m.ns == 'poses']
    assert [pose_xy_yaw(m.pose) for m in arrows] == [pytest.approx((-5.0, 1.0, 0.5))]


def test_a_pose_in_another_frame_is_rejected_and_odometry_is_a_start(ros):
    """A start pose in odom for targets in map: ERROR status; Odometry in map: planned."""
    from geometry_msgs.msg import PoseStamped

    planner, probe = ros(time_limit=0.5, seed=1, use_start=True, end='pose')
    starts = probe.node.create_publisher(PoseStamped, 'start', 10)
    ends = probe.node.create_publisher(PoseStamped, 'end_pose', 10)
    odometry = probe.node.create_publisher(Odometry, 'odom', 10)
    probe.wait_ready()
    assert probe.spin_until(lambda: starts.get_subscription_count() > 0 and
                            ends.get_subscription_count() > 0 and
                            odometry.get_subscription_count() > 0, 20.0)
    starts.publish(stamped(0.0, -6.0, 1.0, frame_id='odom'))
    ends.publish(stamped(6.0, 6.0, 0.0))
    probe.spin_for(0.3)
    probe.publish(TARGETS)
    assert probe.spin_until(lambda: probe.messages(Log.ERROR, "start pose is in frame 'odom'"),
                            10.0)
    assert probe.spin_until(lambda: probe.inbox['status'] and
                            probe.inbox['status'][-1][1].level == DiagnosticStatus.ERROR, 5.0)
    msg = Odometry()
    msg.header.frame_id = 'map'
    msg.pose.pose = stamped(0.0, -6.0, 1.0).pose
    odometry.publish(msg)
    probe.spin_for(0.3)
    probe.publish(TARGETS[:-1])
    _, path, waypoints = probe.next_path(1)
    assert pose_xy_yaw(path.poses[0].pose) == pytest.approx((0.0, -6.0, 1.0), abs=1e-9)
    assert pose_xy_yaw(path.poses[-1].pose) == pytest.approx((6.0, 6.0, 0.0), abs=1e-6)


def test_target_headings_are_kept_within_the_tolerance(ros):
    """use_target_headings: every waypoint's heading within heading_tolerance of its target's."""
    from msg_adapters import yaw_to_quaternion

    planner, probe = ros(time_limit=0.5, seed=1, use_target_headings=True,
                         heading_tolerance=0.2)
    probe.wait_ready()
    yaws = np.linspace(-3.0, 3.0, len(TARGETS))
    msg = PoseArray()
    msg.header.frame_id = 'map'
    for (x, y), yaw in zip(TARGETS, yaws):
        pose = Pose()
        pose.position.x, pose.position.y = x, y
        (pose.orientation.x, pose.orientation.y, pose.orientation.z,
         pose.orientation.w) = yaw_to_quaternion(yaw)
        msg.poses.append(pose)
    assert probe.spin_until(lambda: probe.targets.get_subscription_count() > 0, 20.0)
    probe.targets.publish(msg)
    _, path, waypoints = probe.next_path(1)
    wanted = dict(zip(TARGETS, yaws))
    for pose in waypoints.poses:
        x, y, yaw = pose_xy_yaw(pose)
        assert abs(math.remainder(yaw - wanted[(x, y)], 2 * math.pi)) <= 0.2 + 1e-9


def test_the_path_carries_the_targets_and_the_start_poses_altitude(ros):
    """Targets at z = 5 m and a start at z = 1 m: waypoints at 5 m, the path from 1 to 5 m."""
    from geometry_msgs.msg import PoseStamped

    planner, probe = ros(time_limit=0.5, seed=1, use_start=True, end='open')
    starts = probe.node.create_publisher(PoseStamped, 'start', 10)
    probe.wait_ready()
    assert probe.spin_until(lambda: starts.get_subscription_count() > 0 and
                            probe.targets.get_subscription_count() > 0, 20.0)
    start = stamped(-5.0, 1.0, 0.5)
    start.pose.position.z = 1.0
    starts.publish(start)
    probe.spin_for(0.3)
    msg = PoseArray()
    msg.header.frame_id = 'map'
    for x, y in TARGETS:
        pose = Pose()
        pose.position.x, pose.position.y, pose.position.z = x, y, 5.0
        msg.poses.append(pose)
    probe.targets.publish(msg)
    _, path, waypoints = probe.next_path(1)
    assert [p.position.z for p in waypoints.poses] == [5.0] * len(TARGETS)
    heights = [p.pose.position.z for p in path.poses]
    assert heights[0] == 1.0 and heights[-1] == pytest.approx(5.0)
    assert all(b >= a - 1e-12 for a, b in zip(heights, heights[1:]))
    assert min(heights) == 1.0 and max(heights) == pytest.approx(5.0)


def test_a_broken_model_file_stops_the_node_at_once(tmp_path):
    """model_path naming a text file: exit status 1 within seconds, our words, no traceback."""
    bad = tmp_path / 'model.npz'
    bad.write_text('not a model\n')
    env = dict(os.environ, ROS_DOMAIN_ID=str(private_domain_id()))
    started = time.monotonic()
    result = subprocess.run(
        [sys.executable, '-m', 'wism_planner.node', '--ros-args', '-p', f'model_path:={bad}'],
        env=env, capture_output=True, text=True, timeout=60.0)
    assert time.monotonic() - started < 30.0
    assert result.returncode == 1
    output = result.stdout + result.stderr
    assert f'model_path: {bad} is not a model file' in output, output
    assert 'Traceback' not in output and 'pickled' not in output


@pytest.mark.parametrize('signum', [signal.SIGTERM, signal.SIGINT], ids=['SIGTERM', 'SIGINT'])
def test_a_signal_mid_plan_ends_the_node_promptly_and_cleanly(signum):
    """SIGTERM / SIGINT during a plan with an LKH child: logged, cancelled status, status 0."""
    domain = private_domain_id()
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain))
    node = subprocess.Popen(
        [sys.executable, '-m', 'wism_planner.node', '--ros-args', '-p', 'time_limit:=30.0',
         '-p', 'method:=mwism-ea'], env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
        text=True)
    context = rclpy.context.Context()
    rclpy.init(context=context, domain_id=domain)
    probe = Probe(context)
    try:
        probe.wait_ready(240.0)
        probe.publish(random_instance(2000, 1.0, seed=7))

        def lkh_children():
            return [pid for pid in os.listdir('/proc') if pid.isdigit() and
                    _parent_of(pid) == node.pid]

        assert probe.spin_until(lkh_children, 30.0)
        children = lkh_children()
        started = time.monotonic()
        node.send_signal(signum)
        output, _ = node.communicate(timeout=30.0)
        # 0.5 s measured here; the margin only guards against a hang.
        assert time.monotonic() - started < 3.0
        assert probe.spin_until(lambda: any(msg.message.startswith('cancelled')
                                            for _, msg in probe.inbox['status']), 5.0)
    finally:
        probe.destroy()
        rclpy.shutdown(context=context)
        if node.poll() is None:
            node.kill()
            node.communicate()
    assert node.returncode == 0, output
    assert f'{signal.Signals(signum).name} received' in output
    assert 'Traceback' not in output and 'context is invalid' not in output
    assert not any(os.path.exists(f'/proc/{pid}') and _parent_of(pid) == node.pid
                   for pid in children)


def _parent_of(pid):
    """Return the parent pid of ``pid`` (Linux /proc), or None once it is gone."""
    try:
        stat = FilePath(f'/proc/{pid}/stat').read_text()
    except OSError:
        return None
    return int(stat.rsplit(')', 1)[1].split()[1])


def _resident_megabytes():
    return int(FilePath('/proc/self/statm').read_text().split()[1]) * os.sysconf(
        'SC_PAGE_SIZE') / 2 ** 20


def test_fuzzed_target_sets_each_get_exactly_one_status(ros):
    """
    Bursts of odd sets (NaN, inf, 1e300, subnormal, empty, odd frames) and parameter changes.

    The node stays up, every set is answered by exactly one status (planned, cancelled,
    preempted or rejected) and memory stays flat.
    """
    from hypothesis import given, settings, strategies as st

    # Long enough a budget that later sets of a burst arrive while one plans.
    planner, probe = ros(time_limit=0.3, seed=1)
    probe.wait_ready()
    published = []
    publish = planner._outputs['status'].publish

    def counted(msg):
        published.append(msg.message)
        publish(msg)

    planner._outputs['status'].publish = counted
    odd = st.sampled_from([math.nan, math.inf, -math.inf, 1e300, -1e300, 5e-324, 0.0])
    coordinate = st.one_of(st.floats(-20.0, 20.0), odd)
    target_set = st.lists(st.tuples(coordinate, coordinate), max_size=40)
    frames = st.sampled_from(['map', '', 'odom', 'a/b c', '\u00e9', 'x' * 200])
    bursts = st.lists(st.tuples(target_set, frames, st.booleans(), st.booleans()),
                      min_size=1, max_size=4)
    count = [0]
    before = _resident_megabytes()

    @settings(max_examples=30, deadline=None, database=None)
    @given(burst=bursts)
    def answered(burst):
        expected = len(published) + len(burst)
        for points, frame_id, polygon, change in burst:
            count[0] += 1
            # A set equal to the last one planned is ignored by design: make each new.
            points = [(x + 100.0 * count[0] if abs(x) < 1e3 else x, y) for x, y in points]
            if polygon:
                # Point32 holds float32: what it cannot hold arrives as infinity.
                points = [tuple(math.copysign(math.inf, v) if abs(v) > 3e38 else v
                                for v in point) for point in points]
            if change:
                planner.set_parameters([Parameter('time_limit', value=0.3 + 0.01 * (
                    count[0] % 2))])
            probe.publish(points, frame_id, polygon=polygon)
        assert probe.spin_until(lambda: len(published) >= expected, 30.0), published[-5:]
        probe.spin_for(0.1)
        assert len(published) == expected, published[-5:]

    answered()
    probe.spin_for(0.5)
    assert planner._service._thread.is_alive()
    assert _resident_megabytes() - before < 100.0


def test_a_replan_starts_from_the_last_tour(ros):
    """A set one target larger: planned from the last tour ('warm' in the status), in budget."""
    planner, probe = ros(time_limit=0.3, seed=1)
    probe.wait_ready()
    points = random_instance(60, 1.0, seed=3)
    probe.publish(points)
    probe.next_path(1)
    t_published = probe.publish(np.vstack([points, [[0.5, 0.5]]]))
    t_path, path, waypoints = probe.next_path(2)
    # 0.3 s measured here; the margin only guards against a stall.
    assert t_path - t_published <= 0.3 + 0.5
    assert len(waypoints.poses) == 61
    assert probe.spin_until(lambda: len(probe.inbox['status']) >= 2, 5.0)
    values = {v.key: v.value for v in probe.inbox['status'][-1][1].values}
    assert values['initial'] == 'warm: the last tour'


def test_bound_time_publishes_the_proven_bound_after_the_path(ros):
    """bound_time > 0: a second, OK status holds a bound no longer than the path's cost."""
    planner, probe = ros(time_limit=0.3, bound_time=1.0, seed=1)
    probe.wait_ready()
    points = random_instance(12, 1.0, seed=5)
    probe.publish(points)
    _, path, waypoints = probe.next_path(1)
    assert probe.spin_until(lambda: len(probe.inbox['status']) >= 2, 10.0)
    planned, bounded = (msg for _, msg in probe.inbox['status'][:2])
    assert planned.level == (DiagnosticStatus.WARN if planned_warnings(planned.message)
                             else DiagnosticStatus.OK)
    assert bounded.message == 'bounded'
    assert bounded.level == DiagnosticStatus.OK
    values = {kv.key: kv.value for kv in bounded.values}
    cost = closed_dubins_length(waypoints, planner.get_parameter('turning_radius').value)
    assert 0.0 < float(values['dtsp_lower_bound']) <= cost * (1.0 + 1e-9)
    assert float(values['optimality_gap']) == pytest.approx(
        cost / float(values['dtsp_lower_bound']) - 1.0, rel=1e-6)
