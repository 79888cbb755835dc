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
Reliability of the planning service: soak, storm, preemption, faults and signals.

Prints one table row per scenario:

- ``sequential``: ``--plans`` plans back to back (20 targets each); RSS growth from the
  10th plan to the last, threads and child processes left;
- ``storm``: target sets at ``--rate`` Hz for ``--seconds``; sets answered (exactly one
  status each) and the delay from the last set to its path;
- ``preempt LKH``: 30 ``mwism-ea`` plans of 1000 targets, each preempted while LKH runs;
  LKH children left;
- ``LKH killed``: plans whose LKH child is killed by a fake elkai; plans answered;
- ``node SIGTERM`` / ``node SIGINT``: the node (real rclpy, when installed) signalled
  once ready (idle; test_node signals it mid-plan); seconds to exit and the exit status.

    python benchmarks/soak.py --plans 1000
"""

import argparse
import os
from pathlib import Path
import signal
import subprocess
import sys
import tempfile
import threading
import time

from wism_planner.instances import random_instance
from wism_planner.service import PlanningService
from wism_planner.solver import warm_up


def resident_megabytes() -> float:
    """Return this process's resident memory in MB (Linux /proc)."""
    pages = int(Path('/proc/self/statm').read_text().split()[1])
    return pages * os.sysconf('SC_PAGE_SIZE') / 2 ** 20


def child_pids() -> list:
    """Return the pids of this process's children (Linux /proc)."""
    me = os.getpid()
    found = []
    for entry in os.listdir('/proc'):
        if entry.isdigit():
            try:
                stat = (Path('/proc') / entry / 'stat').read_text()
            except OSError:
                continue
            if int(stat.rsplit(')', 1)[1].split()[1]) == me:
                found.append(int(entry))
    return found


class Recorder:
    """
    Counts what a PlanningService reports.

    It keeps each status's time, level and message and each result's time, not the
    tours: the soak measures the service's memory, not the recorder's.
    """

    def __init__(self):
        self.statuses = []
        self.results = []
        self.lock = threading.Lock()

    def on_status(self, status):
        with self.lock:
            self.statuses.append((time.perf_counter(), status.level, status.message))

    def on_result(self, request, tour, poses):
        with self.lock:
            self.results.append(time.perf_counter())


def service(parameters):
    recorder = Recorder()
    svc = PlanningService(parameters, on_status=recorder.on_status,
                          on_result=recorder.on_result, warm_up=False)
    svc.start()
    return svc, recorder


def wait_for(predicate, timeout):
    deadline = time.perf_counter() + timeout
    while not predicate() and time.perf_counter() < deadline:
        time.sleep(0.002)
    return predicate()


def sequential(plans):
    threads = threading.active_count()
    svc, recorder = service({'time_limit': 0.02, 'seed': 1})
    rss = []
    try:
        for k in range(plans):
            svc.submit(random_instance(20, 1.0, seed=k))
            wait_for(lambda: len(recorder.statuses) > k, 30.0)
            if k in (9, plans - 1):
                rss.append(resident_megabytes())
    finally:
        svc.shutdown()
    answered = len(recorder.statuses)
    return (f'{answered}/{plans} answered; RSS {rss[0]:.0f} -> {rss[-1]:.0f} MB '
            f'(+{rss[-1] - rss[0]:.1f} MB); threads {threads} -> '
            f'{threading.active_count()}; children {len(child_pids())}')


def storm(rate, seconds):
    svc, recorder = service({'time_limit': 0.2, 'seed': 1})
    sent = 0
    started = time.perf_counter()
    try:
        while time.perf_counter() - started < seconds:
            svc.submit(random_instance(30, 1.0, seed=sent))
            sent += 1
            time.sleep(max(0.0, started + sent / rate - time.perf_counter()))
        last = time.perf_counter()
        wait_for(lambda: len(recorder.statuses) >= sent, 30.0)
    finally:
        svc.shutdown()
    delay = recorder.results[-1] - last if recorder.results else float('nan')
    return (f'{sent} sets in {seconds:g} s: {len(recorder.statuses)} statuses, '
            f'{len(recorder.results)} planned; last set to its path {delay:.2f} s')


def preempt_lkh(count):
    svc, recorder = service({'time_limit': 30.0, 'method': 'mwism-ea', 'seed': 1})
    most = 0
    try:
        for k in range(count):
            svc.submit(random_instance(1000, 1.0, seed=k))
            wait_for(lambda: child_pids(), 10.0)
            most = max(most, len(child_pids()))
        svc.cancel()
        wait_for(lambda: not svc.busy, 10.0)
    finally:
        svc.shutdown()
    wait_for(lambda: not child_pids(), 5.0)
    return (f'{count} preempted plans, at most {most} LKH child at once; '
            f'{len(recorder.statuses)} statuses; children left {len(child_pids())}')


def lkh_killed(count):
    fake = tempfile.mkdtemp()
    os.makedirs(os.path.join(fake, 'elkai'))
    Path(fake, 'elkai', '__init__.py').write_text('')
    Path(fake, 'elkai', '_elkai.py').write_text(
        'import os\nimport signal\n\n\ndef solve_problem(params, problem):\n'
        '    os.kill(os.getpid(), signal.SIGKILL)\n')
    previous = os.environ.get('PYTHONPATH')
    os.environ['PYTHONPATH'] = fake
    svc, recorder = service({'time_limit': 1.0, 'method': 'baseline'})
    try:
        for k in range(count):
            svc.submit(random_instance(200, 1.0, seed=k))
            wait_for(lambda: len(recorder.statuses) > k, 30.0)
    finally:
        svc.shutdown()
        if previous is None:
            del os.environ['PYTHONPATH']
        else:
            os.environ['PYTHONPATH'] = previous
    planned = [level for _, level, message in recorder.statuses
               if message.startswith('planned')]
    warned = [level for level in planned if level == 'warn']
    return (f'{len(planned)}/{count} planned, {len(warned)} with the LKH warning; '
            f'children left {len(child_pids())}')


def node_signal(signum):
    try:
        import rclpy  # noqa: F401
    except ImportError:
        return 'skipped: rclpy is not installed'
    env = dict(os.environ, ROS_DOMAIN_ID=str(50 + os.getpid() % 50))
    node = subprocess.Popen([sys.executable, '-m', 'wism_planner.node', '--ros-args', '-p',
                             'time_limit:=30.0'], env=env, stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True)
    for line in node.stdout:
        if 'ready' in line:
            break
    time.sleep(0.2)
    started = time.perf_counter()
    node.send_signal(signum)
    output, _ = node.communicate(timeout=60.0)
    return (f'exit {node.returncode} after {time.perf_counter() - started:.2f} s; '
            f"{'a traceback' if 'Traceback' in output else 'no traceback'}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--plans', type=int, default=1000)
    parser.add_argument('--rate', type=float, default=100.0, help='storm rate (Hz)')
    parser.add_argument('--seconds', type=float, default=10.0, help='storm length (s)')
    args = parser.parse_args()
    for method in ('awism-ea', 'mwism-ea', 'baseline'):
        warm_up(method)
    rows = [('sequential', lambda: sequential(args.plans)),
            ('storm', lambda: storm(args.rate, args.seconds)),
            ('preempt LKH', lambda: preempt_lkh(30)),
            ('LKH killed', lambda: lkh_killed(10)),
            ('node SIGTERM', lambda: node_signal(signal.SIGTERM)),
            ('node SIGINT', lambda: node_signal(signal.SIGINT))]
    print('| scenario | result |')
    print('|---|---|')
    for name, scenario in rows:
        print(f'| {name} | {scenario()} |', flush=True)


if __name__ == '__main__':
    main()
