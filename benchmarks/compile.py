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
Where a cold start's compile time goes: numba's compile events of each method's warm-up.

Each method warms up in a fresh interpreter on an empty numba cache (its own, or with
``--shared`` one cache for the methods in the order given, as a user who switches
methods pays), compiling in that process alone unless ``--processes`` says otherwise
(``--processes 0``: the cold start users get, on every core).  Prints the warm-up's
seconds, the compile seconds per package kernel (its own, callees' compiles left out;
summed over its signatures) and every kernel compiled for more than one signature or for
a literal argument (a constant passed from a kernel: numba specialises on it and
compiles the callee and everything it calls again).  ``--write-hints`` writes every
method's compiles to the package's ``kernels.json``, the order in which a cold warm-up
compiles them on every core (:mod:`wism_planner.kernel_cache`).
"""

import argparse
import json
import os
import subprocess
import sys
import tempfile

CHILD = """
import json, sys, time
import numba.core.event as event
from numba.core import types

from wism_planner.solver import warm_up

stack, compiled = [], []


class Timer(event.Listener):

    def on_start(self, e):
        stack.append([time.perf_counter(), 0.0])

    def on_end(self, e):
        start, nested = stack.pop()
        seconds = time.perf_counter() - start
        if stack:
            stack[-1][1] += seconds
        function = e.data['dispatcher'].py_func
        args = e.data['args']
        compiled.append({
            'kernel': function.__module__ + ':' + function.__qualname__,
            'signature': [repr(a) for a in args],
            'own': seconds - nested,
            'literals': [f'{i}: {a}' for i, a in enumerate(args) if isinstance(a, types.Literal)],
        })


event.register('numba:compile', Timer())
seconds = warm_up(sys.argv[1])
print(json.dumps({'seconds': seconds, 'compiled': compiled}))
"""


def measure(method: str, cache_dir: str, processes: int = 1) -> dict:
    """Warm ``method`` up in a fresh interpreter on ``cache_dir``; its compile events."""
    env = dict(os.environ, NUMBA_CACHE_DIR=cache_dir, WISM_PLANNER_CACHE_DIR=cache_dir,
               WISM_PLANNER_COMPILE_PROCESSES=str(processes))
    out = subprocess.run([sys.executable, '-c', CHILD, method], env=env, check=True,
                         capture_output=True, text=True).stdout
    return json.loads(out.strip().splitlines()[-1])


def report(method: str, result: dict, top: int) -> None:
    """Print one method's warm-up: total, the costliest kernels, the repeated ones."""
    own, signatures, literals = {}, {}, {}
    for entry in result['compiled']:
        kernel = entry['kernel']
        own[kernel] = own.get(kernel, 0.0) + entry['own']
        signatures[kernel] = signatures.get(kernel, 0) + 1
        if entry['literals']:
            literals.setdefault(kernel, []).append(', '.join(entry['literals']))
    package = {k: v for k, v in own.items() if k.startswith('wism_planner.')}
    print(f"\n{method}: warm-up {result['seconds']:.1f} s, {len(result['compiled'])} "
          f'compiles, {sum(own.values()):.1f} s in them ({sum(package.values()):.1f} s in '
          f'{len(package)} package kernels)')
    for kernel, seconds in sorted(package.items(), key=lambda item: -item[1])[:top]:
        print(f'  {seconds:6.2f} s  {kernel}')
    repeated = {k: n for k, n in signatures.items()
                if k in package and (n > 1 or k in literals)}
    if repeated:
        print('  compiled more than once, or for a literal argument:')
        for kernel, count in sorted(repeated.items()):
            why = '; '.join(literals.get(kernel, [])) or 'none'
            print(f'    {count} x {kernel} ({package[kernel]:.2f} s), literals: {why}')


def main():
    from wism_planner import kernel_cache
    from wism_planner.solver import METHODS
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument('--methods', nargs='+', default=['awism-ea'], choices=METHODS)
    parser.add_argument('--shared', action='store_true',
                        help='one cache for the methods in turn (what each adds)')
    parser.add_argument('--top', type=int, default=12, help='kernels listed per method')
    parser.add_argument('--processes', type=int, default=1,
                        help='compiling processes (WISM_PLANNER_COMPILE_PROCESSES; 0: one a '
                             'core, as users get; only 1 sees every compile)')
    parser.add_argument('--write-hints', action='store_true',
                        help="write every method's compiles (own caches) to the package's "
                             'kernels.json, which a cold warm-up compiles on every core')
    args = parser.parse_args()
    if args.write_hints:
        args.methods, args.shared, args.processes = list(METHODS), False, 1
    hints = {}
    with tempfile.TemporaryDirectory() as shared:
        for method in args.methods:
            if args.shared:
                result = measure(method, shared, args.processes)
            else:
                with tempfile.TemporaryDirectory() as own:
                    result = measure(method, own, args.processes)
            report(method, result, args.top)
            hints[method] = [(entry['kernel'], entry['signature'], entry['own'])
                             for entry in result['compiled']
                             if entry['kernel'].startswith('wism_planner.')]
    if args.write_hints:
        kernel_cache.write_hints(hints)
        print(f'\nwrote {kernel_cache.HINTS}')


if __name__ == '__main__':
    main()
