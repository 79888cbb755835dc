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
The planning service behind the ROS node, free of ROS.

It owns one worker thread and a one-slot "latest request" holder: a new target set
replaces any waiting one and cancels the running plan (nothing is delivered for a
cancelled plan); a set identical to the one being planned or last planned (same
frame, points and parameters) is ignored, so a topic republished at 1 Hz does not
restart the planner.  Parameters are validated here, one by one and together, and
apply to the next run.  Results, progress (rate-limited) and log lines go to
callbacks; the ROS node turns them into messages.  A callback that raises is
logged and never stops the worker.
"""

from dataclasses import dataclass, replace
import math
import threading
import time
import traceback

import numpy as np

from . import etsp, kernel_cache
from .bound import dtsp_lower_bound
from .problem import tolerance_intervals
from .replan import match_targets, seedable
from .solver import (DEFAULT_METHOD, DEFAULT_TIME_LIMIT, first_aid_tour, is_warm, METHODS,
                     plan_tour, PlanParameters, warm_up)
from .surrogate import load_model
from .validation import check_points, check_pose, Choice, Flag, Interval, Text

# Fewer seconds per target than this in the budget earns a warning (the tour is still
# planned): the final headings alone take 1-1.6 ms per target, the search several times
# that.
_SECONDS_PER_TARGET = 0.01
# The path's sampling and on_result (the node builds and publishes its messages) are
# inside time_limit: the plan's budget leaves them their measured seconds per target
# (a running mean; this first guess measured 0.2-0.4 s at n = 5000 under rclpy), at most
# this share of the budget.
_OUTPUT_SECONDS_PER_TARGET = 6e-5
_OUTPUT_SHARE = 0.25
_OUTPUT_SMOOTHING = 0.5
# A first-aid path is sampled interpreted (measured alone 90 us a leg and 11 us a pose;
# about twice that beside the compile): its poses may take this share of time_limit, and
# its legs and poses are kept from the plan's budget (at most half of it).
_FIRST_AID_SECONDS_PER_LEG = 1.5e-4
_FIRST_AID_SECONDS_PER_POSE = 2e-5
_FIRST_AID_PATH_SHARE = 0.2


@dataclass(frozen=True)
class ParameterSpec:
    """One node parameter: default, description, constraint (validation.py's), read-only."""

    default: object
    description: str
    constraint: object
    read_only: bool = False

    @property
    def kind(self) -> type:
        """Return the parameter's Python type (float, int, bool, str)."""
        return type(self.default)


def _planner_parameters() -> dict:
    """Return the node parameters of plan_tour's options, from their declarations."""
    specs = {}
    for name, declared in PlanParameters.declared().items():
        if declared.metadata['node']:
            specs[name] = ParameterSpec(declared.default, declared.metadata['description'],
                                        declared.metadata['constraint'])
    return specs


# The node's own parameters, then plan_tour's (every option a YAML file can hold and
# that keeps the time budget).
PARAMETERS = {
    'time_limit': ParameterSpec(DEFAULT_TIME_LIMIT, 'Total planning budget from receipt to '
                                'publication [s]', Interval(float, 0.01, 3600.0)),
    'turning_radius': ParameterSpec(1.0, 'Minimum turning radius of the vehicle [m]',
                                    Interval(float, 1e-6, 1e6)),
    'path_resolution': ParameterSpec(0.1, 'Spacing of the poses of the published path [m]',
                                     Interval(float, 1e-4, 1e4)),
    'max_path_poses': ParameterSpec(100000, 'Most poses in the published path; a longer '
                                            'tour is sampled more coarsely (with a warning)',
                                    Interval(int, 2, 10000000)),
    'frame_id': ParameterSpec('map', 'Frame of the outputs when the input header has none',
                              Text()),
    'cost_rate': ParameterSpec(10.0, 'Most best_cost / best_estimate messages per second '
                                     'while planning [Hz]; 0 publishes only the final cost',
                               Interval(float, 0.0, 1000.0)),
    'method': ParameterSpec(DEFAULT_METHOD, 'Planner: ' + ', '.join(METHODS), Choice(METHODS)),
    'seed': ParameterSpec(-1, 'Random seed; -1 draws a fresh one per run',
                          Interval(int, -1, 2**31 - 1)),
    'model_path': ParameterSpec('', 'Surrogate model file (.npz); empty: the shipped model',
                                Text(), read_only=True),
    'use_start': ParameterSpec(False, 'Plan from the latest start pose (topics start, odom); '
                               'a set waits for the first pose', Flag()),
    'end': ParameterSpec('closed', 'Where the path ends: closed (back to the start pose, or a '
                         'closed tour), open (at the last target), pose (at the latest '
                         'end_pose)', Choice(('closed', 'open', 'pose'))),
    'use_target_headings': ParameterSpec(False, "Each PoseArray target's orientation is its "
                                         'heading, within heading_tolerance', Flag()),
    'heading_tolerance': ParameterSpec(0.0, 'Allowed deviation from a target heading [rad] '
                                       '(pi or more: free)', Interval(float, 0.0, 4.0)),
    'warm_start': ParameterSpec(True, 'Plan a set that shares targets with the last planned '
                                'tour (same frame) from that tour', Flag()),
    'bound_time': ParameterSpec(0.0, 'After each closed tour with free headings, seconds '
                                'spent proving a lower bound on every tour through the set '
                                '(a second status gives it); 0: off',
                                Interval(float, 0.0, 3600.0)),
    **_planner_parameters(),
}
#: The poses a plan may need, by name: what ``set_pose`` takes and the topics that give them.
POSE_TOPICS = {'start': ('start', 'odom'), 'end': ('end_pose',)}
_PLANNER = tuple(name for name in PARAMETERS if name in PlanParameters.declared())


def coerce_parameter(name: str, value):
    """
    Return ``value`` as parameter ``name``'s type, or raise ValueError with the reason.

    Integers are accepted for floating-point parameters (``time_limit 5``).
    """
    spec = PARAMETERS.get(name)
    if spec is None:
        raise ValueError(f'unknown parameter {name!r}')
    return spec.constraint.check(value, name)


def plan_parameters(values: dict) -> PlanParameters:
    """Return the PlanParameters of a node parameter set (``model_path`` as the model)."""
    return PlanParameters().replace(model=values['model_path'] or None,
                                    **{name: values[name] for name in _PLANNER})


def check_parameters(values: dict) -> dict:
    """
    Return a complete, validated parameter set: defaults updated with ``values``.

    :raises ValueError: naming the first invalid parameter or inconsistent pair.
    """
    merged = {name: spec.default for name, spec in PARAMETERS.items()}
    for name, value in values.items():
        merged[name] = coerce_parameter(name, value)
    plan_parameters(merged)
    return merged


@dataclass(frozen=True)
class PlanRequest:
    """
    A target set to plan: (n, 2) points in metres, its frame and the parameters.

    ``headings`` (n,) are the targets' own (rad) or None; ``poses`` the start and end
    poses known when it arrived, as (name, (x, y, yaw), frame_id) rows.
    """

    points: np.ndarray
    frame_id: str
    parameters: dict
    received: float
    headings: np.ndarray | None = None
    poses: tuple = ()

    def key(self) -> tuple:
        """Return what makes two requests the same plan."""
        headings = None if self.headings is None else self.headings.tobytes()
        return (self.frame_id, self.points.shape, self.points.tobytes(), headings,
                tuple(sorted(self.parameters.items())), self.poses)

    def needed_poses(self) -> tuple:
        """Return the names of the poses this plan needs ('start', 'end')."""
        p = self.parameters
        return (('start',) if p['use_start'] else ()) + (('end',) if p['end'] == 'pose' else ())


@dataclass(frozen=True)
class PlanStatus:
    """
    How one request ended: what a robot stack can wait on.

    ``level`` is 'ok' (planned), 'warn' (planned with warnings, or cancelled) or 'error'
    (rejected, or failed); ``message`` starts with 'planned', 'cancelled', 'rejected:'
    or 'failed:'; ``values`` maps names (targets, cost, lower_bound, gap, elapsed,
    stop_reason, method, frame_id, start, end, initial: 'fresh' or 'warm: the last tour')
    to their values as text (numbers as Python writes floats: they read back exactly).
    """

    level: str
    message: str
    values: dict


class PlanningService:
    """
    Plans target sets on one worker thread; the newest request preempts the others.

    :param parameters: initial parameter values (validated; defaults for the rest).
    :param on_result: called as ``on_result(request, tour, poses)`` for every finished
        plan; ``poses`` is the sampled path, (M, 3) rows of x, y (m), yaw (rad).
    :param on_progress: called as ``on_progress(request, event)`` with a
        :class:`~wism_planner.tour.PlanProgress` at most ``cost_rate`` times per
        second (the final cost comes with the result).
    :param on_log: called as ``on_log(level, message)``, level 'info', 'warning' or
        'error'.
    :param on_status: called as ``on_status(status)`` with a :class:`PlanStatus` for
        every request that ends: planned (after ``on_result``), cancelled, preempted
        (cancelled), rejected or failed.
    :param warm_up: plan a tiny instance first, so the kernels are compiled or loaded
        before the first real request (which waits for it, queued; its budget starts
        when planning can start).  Where that means compiling (numba's cache lacks the
        kernels: a first start after an install or an upgrade) the service is ready at
        once and plans first-aid paths (:func:`~wism_planner.solver.first_aid_tour`, a
        warning in each status) while the method's kernels compile beside them; once they
        are in, the last set planned so is planned again by the method.
    :raises ValueError: on invalid parameters; :class:`~wism_planner.surrogate.ModelFileError`
        when ``model_path`` names no readable model.
    """

    def __init__(self, parameters: dict | None = None, *, on_result=None, on_progress=None,
                 on_log=None, on_status=None, warm_up: bool = True):
        self._parameters = check_parameters(parameters or {})
        if self._parameters['model_path']:
            # Read-only: a file that cannot be a model fails here, not in every plan.
            load_model(self._parameters['model_path'])
        self._on_result = on_result or (lambda request, tour, poses: None)
        self._on_progress = on_progress or (lambda request, event: None)
        self._on_log = on_log or (lambda level, message: None)
        self._on_status = on_status or (lambda status: None)
        self._warm_up = warm_up
        self._lock = threading.Condition()
        self._pending = None
        self._current = None
        self._last_key = None
        # The latest start and end poses, name -> ((x, y, yaw), frame_id), and a set
        # that waits for one.
        self._poses = {}
        self._waiting = None
        # The last tour planned (not cancelled) and its frame: a warm start's initial.
        self._last_tour = None
        self._output_per_target = _OUTPUT_SECONDS_PER_TARGET
        # Methods whose kernels load in the background, and the last method planned with.
        self._loading = set()
        self._warm_method = None
        # The last request planned first-aid (None once a method planned after it).
        self._first_aid = None
        self._cancel = threading.Event()
        # Whether the lower bound of the last plan (bound_time) is being proven.
        self._bounding = False
        self._stopping = False
        self._ready = threading.Event()
        self._ready_at = -math.inf
        self._thread = threading.Thread(target=self._run, name='wism_planner', daemon=True)
        self.completed = 0
        self.cancelled = 0

    # The caller's side (the ROS executor's threads).

    def start(self) -> None:
        """Start the worker thread (warm-up first)."""
        self._thread.start()

    @property
    def ready(self) -> bool:
        """Return True once the warm-up is done."""
        return self._ready.is_set()

    @property
    def busy(self) -> bool:
        """Return True while a plan runs or waits."""
        with self._lock:
            return self._current is not None or self._pending is not None or self._bounding

    @property
    def parameters(self) -> dict:
        """Return a copy of the parameters the next run will use."""
        with self._lock:
            return dict(self._parameters)

    def set_parameters(self, values: dict) -> dict:
        """
        Validate ``values`` against the current set and apply them to the next run.

        :raises ValueError: with the reason; nothing changes then.
        """
        with self._lock:
            self._parameters = self._updated(values)
            method = self._parameters['method']
            if self._ready.is_set() and not is_warm(method) and method not in self._loading:
                # Compiled (or loaded) beside the running plans; they keep the method that
                # is warm until it is done.
                self._loading.add(method)
                threading.Thread(target=self._load, args=(method,), daemon=True,
                                 name=f'wism_planner warm-up {method}').start()
            return dict(self._parameters)

    def _load(self, method, compiling=None, settled=None):
        """
        Warm ``method`` up (:func:`warm_up`); log when it is ready.

        The start-up's warm-up gives two events: ``compiling``, set when the warm-up must
        compile (numba's cache lacks the kernels), and ``settled``, set then or when the
        warm-up has ended; it says "ready" itself unless it compiled.
        """
        started = time.perf_counter()
        first = settled is not None
        compiling = threading.Event() if compiling is None else compiling

        def on_compile():
            compiling.set()
            if first:
                settled.set()

        try:
            warm_up(method, self._parameters['model_path'] or None, on_compile=on_compile)
            seconds = time.perf_counter() - started
            if first and not compiling.is_set():
                self._log('info', f'ready (kernels loaded in {seconds:.1f} s)')
            else:
                self._log('info', f'method {method} ready (kernels loaded in {seconds:.1f} s)')
            with self._lock:
                if self._warm_method is None:
                    self._warm_method = method
        except Exception as error:  # noqa: B902 - a failed warm-up leaves the old method
            self._log('error', f'warm-up failed: {error}' if first else
                      f'warm-up of method {method} failed: {error}')
        finally:
            with self._lock:
                self._loading.discard(method)
                again = self._again()
            self._log_again(again)
            if first:
                settled.set()

    def _again(self):
        """
        Queue the last first-aid set again once its method is warm; return it, or None.

        Only when nothing else is planned or queued; called under the lock.
        """
        request = self._first_aid
        if request is None or not is_warm(request.parameters['method']) or self._stopping or \
                self._pending is not None or self._current is not None or \
                self._waiting is not None:
            return None
        self._first_aid = None
        # Its whole budget again, from now.
        self._pending = replace(request, received=time.perf_counter())
        self._lock.notify_all()
        return request

    def _log_again(self, request):
        if request is not None:
            self._log('info', f'planning the last target set ({len(request.points)} targets) '
                      f'again with {request.parameters["method"]}: its path was first-aid')

    def check_parameters(self, values: dict) -> None:
        """Raise ValueError if applying ``values`` would give an invalid set."""
        with self._lock:
            self._updated(values)

    def _updated(self, values):
        """Return the current set with ``values`` applied, validated (hold the lock)."""
        for name in values:
            if name in PARAMETERS and PARAMETERS[name].read_only and \
                    values[name] != self._parameters[name]:
                raise ValueError(f'{name} is read-only')
        return check_parameters({**self._parameters, **values})

    def submit(self, points, frame_id: str = '', headings=None) -> str:
        """
        Queue a target set; returns 'queued', 'waiting', 'duplicate' or 'rejected: <reason>'.

        ``points`` (n, 2), or (n, 3) with the targets' altitudes (carried to the path);
        ``headings`` (n,) are the targets' own (rad; used with ``use_target_headings``).
        Rejected sets (empty, NaN/inf) are logged once and change nothing.  A set that
        needs a pose not received yet (``use_start``, ``end`` 'pose') waits for it
        ('waiting', a 'warn' status); a newer set replaces it.
        """
        frame = frame_id or self._parameters['frame_id']
        try:
            pts = check_points(points, altitudes=True)
            if headings is not None:
                headings = np.asarray(headings, dtype=np.float64).copy()
                if headings.shape != (len(pts),) or not np.all(np.isfinite(headings)):
                    raise ValueError('the target headings must be finite, one per target')
        except ValueError as error:
            self._log('error', f'target set rejected: {error}')
            self._status('error', f'rejected: {error}', frame_id=frame)
            return f'rejected: {error}'
        with self._lock:
            if self._stopping:
                return 'rejected: shutting down'
            request = PlanRequest(points=pts.copy(), frame_id=frame,
                                  parameters=dict(self._parameters),
                                  received=time.perf_counter(), headings=headings)
            request = replace(request, poses=self._known_poses(request))
            key = request.key()
            for other in (self._pending, self._waiting):
                if other is not None and other.key() == key:
                    return 'duplicate'
            if self._pending is None and self._waiting is None and key == self._last_key:
                return 'duplicate'
            missing = [name for name in request.needed_poses() if name not in self._poses]
            if self._current is not None:
                self._cancel.set()
            # A set still queued when a newer one comes is never planned: it is told so.
            replaced = self._pending
            first = self._waiting is None
            if not missing:
                self._waiting, self._pending = None, request
                self._lock.notify_all()
            else:
                self._waiting, self._pending = request, None
        if replaced is not None:
            self._status('warn', 'cancelled: preempted by a newer target set before planning',
                         targets=len(replaced.points), frame_id=replaced.frame_id)
        if not missing:
            return 'queued'
        topics = ' or '.join(POSE_TOPICS[missing[0]])
        if first:
            self._log('warning', f'waiting for the first {missing[0]} pose (topic {topics}) '
                      f'to plan {len(pts)} targets')
        self._status('warn', f'waiting for a {missing[0]} pose (topic {topics})',
                     targets=len(pts), frame_id=frame)
        return 'waiting'

    def set_pose(self, name: str, pose, frame_id: str = '') -> str:
        """
        Keep the latest ``name`` pose ('start' or 'end'); returns 'kept' or 'rejected: ...'.

        A set waiting for it is queued now.  Poses are (x, y, yaw) in metres and radians;
        one that is not finite is logged and dropped.
        """
        if name not in POSE_TOPICS:
            raise ValueError(f'name must be one of {tuple(POSE_TOPICS)}; got {name!r}')
        try:
            pose = check_pose(pose, f'the {name} pose')
        except ValueError as error:
            self._log('error', f'{name} pose rejected: {error}')
            return f'rejected: {error}'
        with self._lock:
            self._poses[name] = (pose, frame_id or self._parameters['frame_id'])
            waiting = self._waiting
            if waiting is not None and all(need in self._poses
                                           for need in waiting.needed_poses()):
                self._waiting = None
                self._pending = replace(waiting, poses=self._known_poses(waiting))
                self._lock.notify_all()
        return 'kept'

    def _known_poses(self, request) -> tuple:
        """Return (name, pose, frame_id) of each pose ``request`` needs and that is known."""
        return tuple((name, *self._poses[name]) for name in request.needed_poses()
                     if name in self._poses)

    def cancel(self) -> bool:
        """
        Stop the running plan and drop a waiting one; True if there was one.

        True means nothing is delivered for it.  The cancelled set still counts as the
        last one planned: republishing it does not restart the planner, a different
        set (or changed parameters) does.
        """
        with self._lock:
            had = self._current is not None or self._pending is not None or \
                self._waiting is not None or self._bounding
            dropped = self._pending or self._waiting
            self._pending = self._waiting = None
            if self._current is not None or self._bounding:
                self._cancel.set()
        if dropped is not None:
            self._status('warn', 'cancelled before planning', targets=len(dropped.points),
                         frame_id=dropped.frame_id)
        return had

    def shutdown(self, timeout: float = 5.0) -> None:
        """Cancel everything and join the worker thread (a plan stops within 0.1 s)."""
        with self._lock:
            self._stopping = True
            self._pending = self._waiting = None
            self._cancel.set()
            self._lock.notify_all()
        if self._thread.is_alive() and self._thread is not threading.current_thread():
            self._thread.join(timeout)

    def _status(self, level, message, **values):
        """Pass a PlanStatus to on_status; a raising callback is logged."""
        try:
            self._on_status(PlanStatus(level, message, {k: str(v) for k, v in values.items()}))
        except Exception:  # noqa: B902 - a failed publish must not stop planning
            self._log('error', 'publishing the status failed:\n' + traceback.format_exc())

    def _log(self, level, message):
        """Pass a log line to on_log; a raising callback only costs its message."""
        try:
            self._on_log(level, message)
        except Exception:  # noqa: B902 - a broken logger must not stop planning
            pass

    # The worker's side.

    def _run(self):
        if not etsp.lkh_available():
            # Once, here: every plan would otherwise carry it (rosdep has no key for elkai).
            self._log('warning', f'{etsp.LKH_MISSING}; in a colcon workspace: pip install elkai')
        if self._warm_up:
            # The warm-up runs beside this thread, which waits for it unless it has to
            # compile (numba's cache lacks the method's kernels: a first start after an
            # install or an upgrade): then sets get first-aid paths meanwhile.
            method = self._parameters['method']
            compiling, settled = threading.Event(), threading.Event()
            with self._lock:
                self._loading.add(method)
            threading.Thread(target=self._load, args=(method, compiling, settled), daemon=True,
                             name=f'wism_planner warm-up {method}').start()
            settled.wait()
            if compiling.is_set():
                self._log('info', f'ready: first-aid paths until {method} has compiled its '
                          'kernels (a first start after an install or an upgrade: about a '
                          'minute on two cores)')
        self._ready_at = time.perf_counter()
        self._ready.set()
        while True:
            with self._lock:
                while self._pending is None and not self._stopping:
                    self._lock.wait()
                if self._stopping:
                    return
                request, self._pending = self._pending, None
                self._current = request
                self._last_key = request.key()
                self._cancel.clear()
            try:
                self._plan(request)
            except Exception as error:  # noqa: B902 - log and keep serving
                self._log('error', 'planning failed unexpectedly:\n' + traceback.format_exc())
                self._status('error', f'failed: {type(error).__name__}: {error}',
                             targets=len(request.points), frame_id=request.frame_id)
                with self._lock:
                    self._last_key = None
            finally:
                with self._lock:
                    self._current = None
                    self._bounding = False

    def _plan(self, request):
        p = request.parameters
        n = len(request.points)
        first_aid = False
        if not is_warm(p['method']):
            with self._lock:
                loading = p['method'] in self._loading
            if loading and self._warm_method is not None:
                self._log('info', f'method {p["method"]} is still loading its kernels: this '
                          f'set is planned with {self._warm_method}')
                p = {**p, 'method': self._warm_method}
            elif loading:
                first_aid = True
        # A set queued during the warm-up gets its whole budget from when planning can
        # start; otherwise the budget counts from its receipt.
        start = max(request.received, self._ready_at)
        budget = p['time_limit'] - (time.perf_counter() - start)
        budget -= min(self._output_per_target * n, _OUTPUT_SHARE * budget)
        first_aid_poses = min(p['max_path_poses'], int(
            _FIRST_AID_PATH_SHARE * p['time_limit'] / _FIRST_AID_SECONDS_PER_POSE))
        if first_aid:
            budget -= min(_FIRST_AID_SECONDS_PER_LEG * n +
                          _FIRST_AID_SECONDS_PER_POSE * first_aid_poses, 0.5 * budget)
        if budget <= 0.0:
            budget = 1e-3
        self._log('info', f'planning {n} targets in frame {request.frame_id!r}: budget '
                  f'{budget:.3f} s of time_limit {p["time_limit"]:g} s, method '
                  f'{"first-aid (" + p["method"] + " compiling)" if first_aid else p["method"]}')
        if n > 3 and p['time_limit'] < _SECONDS_PER_TARGET * n:
            self._log('warning', f'{n} targets in {p["time_limit"]:g} s is a tight budget '
                      f'(about {_SECONDS_PER_TARGET * n:g} s or more gives a good '
                      'tour); planning anyway')
        rate = p['cost_rate']
        last = {'time': -math.inf}

        def on_progress(event):
            now = time.perf_counter()
            if rate > 0 and now - last['time'] >= 1.0 / rate:
                last['time'] = now
                try:
                    self._on_progress(request, event)
                except Exception:  # noqa: B902 - a broken subscriber must not stop planning
                    self._log('error', 'progress callback failed:\n' + traceback.format_exc())

        poses = {name: (pose, frame) for name, pose, frame in request.poses}
        for name, (pose, frame) in poses.items():
            if frame != request.frame_id:
                reason = (f'the {name} pose is in frame {frame!r}, the targets in '
                          f'{request.frame_id!r}; send them in one frame')
                self._log('error', f'target set rejected: {reason}')
                self._status('error', f'rejected: {reason}', targets=n,
                             frame_id=request.frame_id)
                return
        initial = None
        if p['warm_start'] and self._last_tour is not None and \
                self._last_tour[1] == request.frame_id and seedable(int(np.sum(match_targets(
                    self._last_tour[0].points, request.points[:, :2]) >= 0)), n):
            initial = self._last_tour[0]
        intervals = None
        if p['use_target_headings'] and request.headings is not None:
            tolerance = p['heading_tolerance']
            intervals = tolerance_intervals(request.headings, tolerance)
        problem = {'turning_radius': p['turning_radius'],
                   'start': poses['start'][0] if 'start' in poses else None,
                   'end': poses['end'][0] if 'end' in poses else p['end'],
                   'heading_intervals': intervals}
        try:
            if first_aid:
                tour = first_aid_tour(request.points, time_limit=budget,
                                      should_stop=self._cancel.is_set, **problem)
            else:
                self._warm_method = p['method']
                tour = plan_tour(request.points, time_limit=budget, initial=initial,
                                 method=p['method'], seed=None if p['seed'] < 0 else p['seed'],
                                 parameters=plan_parameters(p), on_progress=on_progress,
                                 should_stop=self._cancel.is_set, **problem)
        except ValueError as error:
            self._log('error', f'target set rejected: {error}')
            self._status('error', f'rejected: {error}', targets=n, frame_id=request.frame_id)
            return
        for duplicate, kept in tour.merged:
            self._log('warning', f'target {duplicate} duplicates target {kept}; they are '
                      'visited together')
        for warning in tour.warnings:
            self._log('warning', warning)
        output_start = time.perf_counter()
        if first_aid:
            # Sampled interpreted too (nothing may compile), into fewer poses.
            with kernel_cache.interpreting():
                poses = self._path(tour, {**p, 'max_path_poses': first_aid_poses})
        else:
            poses = self._path(tour, p)
        with self._lock:
            # Decided under the lock cancel() takes: either it came first and nothing is
            # delivered, or this run is no longer current and cancel() answers False.
            cancelled = self._cancel.is_set()
            preempted = self._pending is not None
            if not cancelled:
                self._current = None
                # Still busy, without a gap, while the bound is proven (it compiles: not
                # beside a first-aid path).
                self._bounding = p['bound_time'] > 0.0 and tour.problem().plain and \
                    not first_aid
        elapsed = time.perf_counter() - request.received
        values = {'targets': n, 'frame_id': request.frame_id, 'method': tour.method,
                  'elapsed': f'{elapsed:.3f}', 'start': tour.start, 'end': tour.end,
                  'initial': 'fresh' if initial is None else 'warm: the last tour'}
        if cancelled:
            self.cancelled += 1
            self._log('info', f'plan for {n} targets cancelled after {elapsed:.2f} s')
            self._status('warn', 'cancelled: preempted by a newer target set' if preempted
                         else 'cancelled', **values)
            return
        self.completed += 1
        with self._lock:
            # A first-aid path is no start for a warm one; the method plans its set again.
            self._first_aid = request if first_aid else None
            again = self._again()
        self._log_again(again)
        if not first_aid:
            self._last_tour = (tour, request.frame_id)
        try:
            self._on_result(request, tour, poses)
        except Exception:  # noqa: B902 - a failed publish must not stop planning
            self._log('error', 'publishing the tour failed:\n' + traceback.format_exc())
        if not first_aid:
            # (A first-aid path is sampled interpreted: not what the method's will take.)
            measured = (time.perf_counter() - output_start) / n
            self._output_per_target += _OUTPUT_SMOOTHING * (measured - self._output_per_target)
        self._status('warn' if tour.warnings else 'ok',
                     'planned' + (f' ({len(tour.warnings)} warnings)' if tour.warnings else ''),
                     **values, cost=tour.cost, lower_bound=tour.lower_bound, gap=tour.gap,
                     stop_reason=tour.stop_reason)
        bound = 'no lower bound' if math.isnan(tour.lower_bound) else \
            f'lower bound {tour.lower_bound:.3f} m, gap {100 * tour.gap:.2f} %'
        self._log('info', f'planned {n} targets: cost {tour.cost:.3f} m, {bound}, '
                  f'{tour.generations} generations, {tour.evaluations} evaluations, '
                  f'{time.perf_counter() - request.received:.2f} s, stopped on '
                  f'{tour.stop_reason}')
        if self._bounding:
            self._bound(tour, p['bound_time'], values)
        elif p['bound_time'] > 0.0 and not first_aid:
            self._log('info', 'bound_time: the lower bound covers closed tours with free '
                      'headings only; this plan has poses or target headings')

    def _bound(self, tour, seconds, values):
        """Prove a lower bound on every tour through the set; a newer set preempts it."""
        try:
            bound = dtsp_lower_bound(tour.points, time_limit=seconds,
                                     turning_radius=tour.turning_radius,
                                     should_stop=lambda: self._cancel.is_set() or
                                     self._pending is not None)
        except ImportError as error:
            self._log('error', f'bound_time: {error}')
            self._status('warn', f'no lower bound: {error}', **values)
            return
        finally:
            with self._lock:
                self._bounding = False
        if bound.stop_reason == 'cancelled':
            self._log('info', 'the lower bound was cut short (cancel, or a newer target set)')
            return
        gap = bound.gap(tour.cost)
        self._log('info', f'proven: every tour through the {len(tour.points)} targets is at '
                  f'least {bound.value:.3f} m; this one at most {100 * gap:.2f} % above '
                  f'optimal ({bound.levels} levels, {bound.elapsed:.1f} s)')
        self._status('ok', 'bounded', **values, cost=tour.cost, dtsp_lower_bound=bound.value,
                     optimality_gap=gap)

    def _path(self, tour, p):
        """Sample the tour every path_resolution m, coarser if max_path_poses needs it."""
        step = tour.path_step(p['path_resolution'], p['max_path_poses'])
        if not math.isfinite(step):
            self._log('warning', f'{len(tour.sequence)} targets need more than '
                      f'max_path_poses = {p["max_path_poses"]} poses; the path holds the '
                      'targets alone')
        elif step != p['path_resolution']:
            self._log('warning', f'the {tour.cost:.1f} m tour at path_resolution '
                      f'{p["path_resolution"]:g} m would exceed max_path_poses = '
                      f'{p["max_path_poses"]}; sampled every {step:.4g} m')
        return tour.sample(step)
