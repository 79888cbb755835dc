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
The node's latency under the real rclpy: start to "ready", then target set -> outputs.

Starts the node in a process of its own, as ``ros2 run`` does (a private domain); this
process, the probe, waits for its "ready" and publishes one target set of each
``--sizes`` (random, d = 1), then, with ``--methods``, sets ``method`` through the node's
parameter service and publishes a 50-target set for each.  Prints, per set, the seconds
from publishing it to the arrival of its ``path`` and ``markers`` (received serialized:
the probe's own deserialization is not counted), its status's stop reason and method.
With an empty numba cache (``NUMBA_CACHE_DIR=$(mktemp -d)``, its warm-up records there too)
the node is ready at once and the sets get first-aid paths (method ``first-aid``) while its
method compiles.
``--odom-rate`` streams the vehicle's odometry to the node meanwhile, as a robot stack does
(its pose is not planned from: ``use_start`` stays off).

`python benchmarks/node.py --time-limit 1.0 --sizes 2 5 6 8 12 200 5000 --methods wiris-ea`
"""

import argparse
import os
import signal
import subprocess
import sys
import tempfile
import time

from diagnostic_msgs.msg import DiagnosticStatus
from geometry_msgs.msg import Pose, PoseArray
from nav_msgs.msg import Odometry, Path
from rcl_interfaces.msg import Log
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from visualization_msgs.msg import MarkerArray

from wism_planner.instances import random_instance
from wism_planner.node import LATCHED

# /rosout keeps the last records for late joiners (Jazzy's rosout profile): the node can
# say "ready" before this process has discovered it.
ROSOUT = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1000,
                    reliability=ReliabilityPolicy.RELIABLE,
                    durability=DurabilityPolicy.TRANSIENT_LOCAL)


def main():
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument('--sizes', type=int, nargs='+', default=[2, 5, 6, 8, 12, 200, 5000])
    parser.add_argument('--time-limit', type=float, default=1.0)
    parser.add_argument('--methods', nargs='*', default=[],
                        help='methods to switch to at run time, one 50-target set each')
    parser.add_argument('--odom-rate', type=float, default=0.0,
                        help='odometry messages a second to the node (0: none)')
    args = parser.parse_args()
    domain = 1 + os.getpid() % 100
    # The node's own log, shown only if it never gets ready.
    node_log = tempfile.TemporaryFile(mode='w+')
    started = time.monotonic()
    planner = subprocess.Popen(
        [sys.executable, '-m', 'wism_planner.node', '--ros-args', '-p',
         f'time_limit:={args.time_limit!r}'], env=dict(os.environ, ROS_DOMAIN_ID=str(domain)),
        stdout=node_log, stderr=subprocess.STDOUT)
    context = rclpy.context.Context()
    rclpy.init(context=context, domain_id=domain)
    probe = rclpy.create_node('wism_planner_benchmark', context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(probe)
    inbox = {'path': [], 'markers': [], 'status': [], 'ready': []}

    def keep(name):
        return lambda msg: inbox[name].append((time.monotonic(), msg))

    probe.create_subscription(Path, 'path', keep('path'), LATCHED, raw=True)
    probe.create_subscription(MarkerArray, 'markers', keep('markers'), LATCHED, raw=True)
    probe.create_subscription(DiagnosticStatus, 'status', keep('status'), LATCHED)
    probe.create_subscription(
        Log, '/rosout', lambda msg: msg.name == 'wism_planner' and 'ready' in msg.msg and
        inbox['ready'].append(time.monotonic()), ROSOUT)
    targets = probe.create_publisher(PoseArray, 'targets', 10)
    if args.odom_rate > 0:
        odometry = probe.create_publisher(Odometry, 'odom', 10)
        odometry_msg = Odometry()
        odometry_msg.header.frame_id = 'map'
        probe.create_timer(1.0 / args.odom_rate, lambda: odometry.publish(odometry_msg))
    parameters = AsyncParameterClient(probe, 'wism_planner')

    def spin_until(predicate, timeout):
        deadline = time.monotonic() + timeout
        while not predicate() and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.01)
        return predicate()

    def plan(n, seed):
        count = len(inbox['path'])
        msg = PoseArray()
        msg.header.frame_id = 'map'
        for x, y in random_instance(n, 1.0, seed=seed):
            pose = Pose()
            pose.position.x, pose.position.y = float(x), float(y)
            msg.poses.append(pose)
        sent = time.monotonic()
        targets.publish(msg)
        if not spin_until(lambda: len(inbox['path']) > count and
                          len(inbox['markers']) > count, 120.0):
            return 'no path within 120 s'
        spin_until(lambda: inbox['status'] and inbox['status'][-1][0] >= sent, 5.0)
        values = {v.key: v.value for v in inbox['status'][-1][1].values}
        return (f'path {inbox["path"][-1][0] - sent:6.3f} s, markers '
                f'{inbox["markers"][-1][0] - sent:6.3f} s, stop reason '
                f'{values.get("stop_reason", "-")}, method {values.get("method", "-")}')

    try:
        spin_until(lambda: inbox['ready'], 600.0)
        if not inbox['ready']:
            node_log.seek(0)
            print(f'not ready within 600 s; its log:\n{node_log.read()}')
            return
        print(f'ready after {inbox["ready"][0] - started:.2f} s (node start to the log line)')
        spin_until(lambda: targets.get_subscription_count() > 0, 20.0)
        for seed, n in enumerate(args.sizes):
            print(f'n = {n:5d}, time_limit {args.time_limit:g} s: {plan(n, seed)}')
        for seed, method in enumerate(args.methods):
            future = parameters.set_parameters([Parameter('method', value=method)])
            if not spin_until(future.done, 10.0) or not future.result().results[0].successful:
                print(f'method -> {method}: not set')
                continue
            print(f'method -> {method}, n = 50: {plan(50, 100 + seed)}')
    finally:
        executor.shutdown()
        probe.destroy_node()
        rclpy.shutdown(context=context)
        planner.send_signal(signal.SIGINT)
        try:
            planner.wait(timeout=20.0)
        except subprocess.TimeoutExpired:
            planner.kill()
            planner.wait()


if __name__ == '__main__':
    main()
