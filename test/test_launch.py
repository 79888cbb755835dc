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


"""The launch file, through launch_testing; skipped where ROS is not sourced."""

import os
import time
import unittest

import pytest

launch_testing_actions = pytest.importorskip('launch_testing.actions')

from ament_index_python.packages import get_package_share_directory  # noqa: E402, I100
from geometry_msgs.msg import Pose, PoseArray  # noqa: E402
from launch import LaunchDescription  # noqa: E402
from launch.actions import IncludeLaunchDescription  # noqa: E402
from launch.launch_description_sources import PythonLaunchDescriptionSource  # noqa: E402
from nav_msgs.msg import Path  # noqa: E402
import rclpy  # noqa: E402

from wism_planner.node import LATCHED  # noqa: E402


@pytest.mark.launch_test
def generate_test_description():
    """Launch wism_planner.launch.py with its default parameter file."""
    launch_file = os.path.join(get_package_share_directory('wism_planner'), 'launch',
                               'wism_planner.launch.py')
    return LaunchDescription([
        IncludeLaunchDescription(PythonLaunchDescriptionSource(launch_file)),
        launch_testing_actions.ReadyToTest(),
    ])


class TestLaunchedPlanner(unittest.TestCase):
    """Targets published to the launched node come back as a latched path."""

    def test_path_is_published(self):
        """A PoseArray on /targets yields a Path on /path in the same frame."""
        rclpy.init()
        node = rclpy.create_node('wism_planner_launch_test')
        try:
            paths = []
            node.create_subscription(Path, 'path', paths.append, LATCHED)
            publisher = node.create_publisher(PoseArray, 'targets', 10)
            deadline = time.monotonic() + 20.0
            while publisher.get_subscription_count() == 0 and time.monotonic() < deadline:
                rclpy.spin_once(node, timeout_sec=0.1)
            msg = PoseArray()
            msg.header.frame_id = 'map'
            for x, y in [(0.0, 0.0), (3.0, 1.5), (-2.0, 4.0), (1.0, -3.0)]:
                pose = Pose()
                pose.position.x, pose.position.y = x, y
                msg.poses.append(pose)
            publisher.publish(msg)
            deadline = time.monotonic() + 60.0
            while not paths and time.monotonic() < deadline:
                rclpy.spin_once(node, timeout_sec=0.1)
            self.assertTrue(paths, 'no path within 60 s')
            self.assertEqual(paths[0].header.frame_id, 'map')
            self.assertGreater(len(paths[0].poses), 4)
        finally:
            node.destroy_node()
            rclpy.shutdown()
