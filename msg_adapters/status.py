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


"""diagnostic_msgs/DiagnosticStatus for how a planning request ended."""

from dataclasses import dataclass

# PlanStatus levels to DiagnosticStatus's constants.
LEVELS = {'ok': 'OK', 'warn': 'WARN', 'error': 'ERROR'}


@dataclass(frozen=True)
class StatusTypes:
    """The message classes of a status (rclpy's generated ones, or rosbags')."""

    DiagnosticStatus: type
    KeyValue: type


def rclpy_status_types() -> StatusTypes:
    """Return the diagnostic message classes of a sourced ROS 2 installation."""
    from diagnostic_msgs.msg import DiagnosticStatus, KeyValue

    return StatusTypes(DiagnosticStatus=DiagnosticStatus, KeyValue=KeyValue)


def plan_status(level: str, message: str, values: dict, name: str, types: StatusTypes):
    """
    Return a DiagnosticStatus: ``level`` 'ok', 'warn' or 'error', ``values`` as key/values.

    The level is the message class's own constant (a byte in rclpy, an int in rosbags).
    """
    if level not in LEVELS:
        raise ValueError(f'level must be one of {tuple(LEVELS)}; got {level!r}')
    return types.DiagnosticStatus(
        level=getattr(types.DiagnosticStatus, LEVELS[level]), name=name, message=message,
        hardware_id='', values=[types.KeyValue(key=str(k), value=str(v))
                                for k, v in values.items()])
