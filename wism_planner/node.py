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
The ROS 2 node: target sets in, Dubins tours out.

A thin layer over :class:`wism_planner.service.PlanningService`: it declares the
parameters (:data:`~wism_planner.service.PARAMETERS`), creates the topics and the
service that :data:`~wism_planner.interface.ENDPOINTS` declares, converts messages with
:mod:`msg_adapters` and publishes what the service reports.
"""

import importlib
import math
import signal
import time


from msg_adapters import (odometry_to_pose, path_to_cdr, plan_status, polygon_to_points,
                          pose_array_altitudes, pose_array_headings, pose_array_to_cdr,
                          pose_array_to_points, pose_stamped_to_pose, rclpy_marker_types,
                          rclpy_status_types, tour_markers)
import numpy as np
from rcl_interfaces.msg import (FloatingPointRange, IntegerRange, ParameterDescriptor,
                                SetParametersResult)
import rclpy
from rclpy.duration import Duration
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.signals import SignalHandlerOptions
from std_msgs.msg import Float64, Header

from .interface import ENDPOINTS
from .service import PARAMETERS, PlanningService
from .surrogate import ModelFileError
from .validation import Choice

# Latched outputs: late subscribers get the last tour (nav2 map_server's profile).
LATCHED = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                     reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)
# Inputs: reliable and volatile, which matches `ros2 topic pub`.
TARGETS_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10,
                         reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.VOLATILE)
_QOS = {'input': TARGETS_QOS, 'latched': LATCHED, 'stream': 10}
# Seconds a shutdown waits, at most, for subscribers to acknowledge the last messages.
_FLUSH_TIMEOUT = 1.0


def interface_type(name: str) -> type:
    """Return the rclpy class of an interface type name, e.g. 'nav_msgs/msg/Path'."""
    package, kind, type_name = name.split('/')
    return getattr(importlib.import_module(f'{package}.{kind}'), type_name)


def _descriptor(name, spec):
    descriptor = ParameterDescriptor(description=spec.description, read_only=spec.read_only)
    constraint = spec.constraint
    if spec.kind is float:
        # Dynamic typing lets `time_limit: 5` through at start-up; the pre-set callback
        # turns integers into doubles and the service validates every value.
        descriptor.dynamic_typing = True
        descriptor.floating_point_range = [FloatingPointRange(
            from_value=float(constraint.low), to_value=float(constraint.high), step=0.0)]
    elif spec.kind is int:
        descriptor.integer_range = [IntegerRange(from_value=int(constraint.low),
                                                 to_value=int(constraint.high), step=1)]
    if isinstance(constraint, Choice):
        descriptor.additional_constraints = constraint.describe()
    return descriptor


class WismPlannerNode(Node):
    """Plans a Dubins tour for every new target set; see the module docstring."""

    def __init__(self, **kwargs):
        super().__init__('wism_planner', **kwargs)
        self._marker_types = rclpy_marker_types()
        self._status_types = rclpy_status_types()
        values = {}
        for name, spec in PARAMETERS.items():
            value = self.declare_parameter(name, spec.default, _descriptor(name, spec)).value
            if spec.kind is float and isinstance(value, int) and not isinstance(value, bool):
                value = float(value)
                self.set_parameters([Parameter(name, Parameter.Type.DOUBLE, value)])
            values[name] = value
        self._outputs = {
            endpoint.name: self.create_publisher(interface_type(endpoint.type_name), endpoint.name,
                                                 _QOS[endpoint.qos])
            for endpoint in ENDPOINTS if endpoint.role == 'pub'}
        self._service = PlanningService(values, on_result=self._publish_tour,
                                        on_progress=self._publish_cost, on_log=self._log,
                                        on_status=self._publish_status)
        self.add_pre_set_parameters_callback(self._integers_to_doubles)
        self.add_on_set_parameters_callback(self._validate_parameters)
        self.add_post_set_parameters_callback(self._apply_parameters)
        callbacks = {'targets': self._on_pose_array, 'targets_polygon': self._on_polygon,
                     'start': self._on_start, 'odom': self._on_odometry,
                     'end_pose': self._on_end_pose, '~/cancel': self._on_cancel}
        for endpoint in ENDPOINTS:
            if endpoint.role == 'sub':
                self.create_subscription(interface_type(endpoint.type_name), endpoint.name,
                                         callbacks[endpoint.name], _QOS[endpoint.qos])
            elif endpoint.role == 'srv':
                self.create_service(interface_type(endpoint.type_name), endpoint.name,
                                    callbacks[endpoint.name])
        self._service.start()
        self.get_logger().info('loading the planner kernels (numba) in the background; '
                               'target sets that arrive meanwhile are queued (where the '
                               'kernels must compile first, they get first-aid paths)')

    # Parameters.

    def _integers_to_doubles(self, parameters):
        converted = []
        for parameter in parameters:
            spec = PARAMETERS.get(parameter.name)
            if spec is not None and spec.kind is float and \
                    parameter.type_ == Parameter.Type.INTEGER:
                parameter = Parameter(parameter.name, Parameter.Type.DOUBLE,
                                      float(parameter.value))
            converted.append(parameter)
        return converted

    def _validate_parameters(self, parameters):
        try:
            self._service.check_parameters({p.name: p.value for p in parameters
                                            if p.name in PARAMETERS})
        except ValueError as error:
            return SetParametersResult(successful=False, reason=str(error))
        return SetParametersResult(successful=True)

    def _apply_parameters(self, parameters):
        values = {p.name: p.value for p in parameters if p.name in PARAMETERS}
        if values:
            self._service.set_parameters(values)
            self.get_logger().info('parameters for the next run: ' + ', '.join(
                f'{name} = {value!r}' for name, value in sorted(values.items())))

    # Inputs.

    def _on_pose_array(self, msg):
        points, frame_id = pose_array_to_points(msg)
        self._service.submit(np.column_stack([points, pose_array_altitudes(msg)]), frame_id,
                             pose_array_headings(msg))

    def _on_start(self, msg):
        self._service.set_pose('start', *pose_stamped_to_pose(msg))

    def _on_odometry(self, msg):
        self._service.set_pose('start', *odometry_to_pose(msg))

    def _on_end_pose(self, msg):
        self._service.set_pose('end', *pose_stamped_to_pose(msg))

    def _on_polygon(self, msg):
        points, frame_id = polygon_to_points(msg)
        self._service.submit(points, frame_id)

    def _on_cancel(self, request, response):
        response.success = self._service.cancel()
        response.message = 'cancelled the running plan' if response.success else \
            'nothing to cancel'
        return response

    # Outputs (called from the planning thread).

    def _header(self, frame_id):
        return Header(stamp=self.get_clock().now().to_msg(), frame_id=frame_id)

    def _publish_cost(self, request, event):
        if not self.context.ok():
            return
        if math.isfinite(event.best_cost):
            self._outputs['best_cost'].publish(Float64(data=float(event.best_cost)))
        if math.isfinite(event.best_estimate):
            self._outputs['best_estimate'].publish(Float64(data=float(event.best_estimate)))

    def _publish_tour(self, request, tour, poses):
        if not self.context.ok():
            return
        header = self._header(request.frame_id)
        ordered = tour.points[tour.sequence]
        # Serialized straight from numpy (rclpy publishes bytes as they are): building
        # 92,000 PoseStamped objects took 2 s.
        self._outputs['path'].publish(path_to_cdr(poses, header))
        self._outputs['waypoints'].publish(pose_array_to_cdr(
            ordered, tour.headings, header,
            None if tour.altitudes is None else tour.altitudes[tour.sequence]))
        self._outputs['markers'].publish(tour_markers(
            ordered, tour.headings, poses, header, self._marker_types,
            size=tour.turning_radius, start=tour.start,
            end=None if isinstance(tour.end, str) else tour.end))
        self._outputs['best_cost'].publish(Float64(data=float(tour.cost)))

    def _publish_status(self, status):
        if not self.context.ok():
            return
        self._outputs['status'].publish(plan_status(
            status.level, status.message, status.values, self.get_name(), self._status_types))

    def _log(self, level, message):
        # One call line per severity: rclpy raises when a line logs at two.
        logger = self.get_logger()
        if level == 'error':
            logger.error(message)
        elif level == 'warning':
            logger.warning(message)
        else:
            logger.info(message)

    def shutdown(self) -> None:
        """Cancel the running plan, join the planning thread and flush the last messages."""
        self._service.shutdown()
        # The cancelled plan's status is published just above; destroying the writer before
        # its subscribers acknowledged it can drop it.  A dead subscriber costs at most this.
        deadline = time.monotonic() + _FLUSH_TIMEOUT
        for publisher in self._outputs.values():
            remaining = max(0.0, deadline - time.monotonic())
            publisher.wait_for_all_acked(Duration(nanoseconds=int(remaining * 1e9)))


# Seconds between the spin's checks for a signal.
_SIGNAL_POLL = 0.05


def main(args=None) -> None:
    """
    Run the node until SIGINT (Ctrl-C), SIGTERM or an external shutdown.

    A signal is logged, cancels the running plan (its LKH child killed, its 'cancelled'
    status published) and ends the process with status 0 within a second.  A
    ``model_path`` that names no readable model ends it at once with exit status 1: a
    planner that could only fail is no use to a robot stack that waits on it.
    """
    # Our own handlers: rclpy's would shut the context down before the node can say why
    # and publish the cancelled plan's status.
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    received = []
    for signum in (signal.SIGINT, signal.SIGTERM):
        signal.signal(signum, lambda signum, frame: received.append(signum))
    node = None
    executor = SingleThreadedExecutor()
    try:
        node = WismPlannerNode()
        executor.add_node(node)
        while not received and rclpy.ok():
            executor.spin_once(timeout_sec=_SIGNAL_POLL)
        if received:
            node.get_logger().info(f'{signal.Signals(received[0]).name} received: cancelling '
                                   'the plan and shutting down')
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except ModelFileError as error:
        rclpy.logging.get_logger('wism_planner').fatal(f'model_path: {error}; not starting')
        raise SystemExit(1) from None
    finally:
        if node is not None:
            node.shutdown()
            node.destroy_node()
        executor.shutdown()
        rclpy.try_shutdown()


if __name__ == '__main__':
    main()
