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
Labelling rate of ``wism-train dataset``: local worker processes against Ray.

Labels the same windows into fresh folders with ``--workers`` local processes and, for
each ``--ray`` address, as Ray tasks (Ray's start-up included: it is part of what a
user waits for), checks that the data is identical and prints windows per second and
Ray's overhead.  `python benchmarks/labelling.py --samples 40000 --ray local`
"""

import argparse
import os
from pathlib import Path
import tempfile
import time

import numpy as np

from wism_planner.training import generate_dataset, load_dataset


def main():
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--samples', type=int, default=40000)
    parser.add_argument('--chunk-size', type=int, default=1000)
    parser.add_argument('--workers', type=int, default=os.cpu_count() or 1)
    parser.add_argument('--ray', nargs='*', default=['local'], metavar='ADDRESS',
                        help='Ray addresses to compare (default: local; none: local only)')
    args = parser.parse_args()
    options = {'samples': args.samples, 'chunk_size': args.chunk_size, 'seed': 0,
               'workers': args.workers, 'progress': False}
    with tempfile.TemporaryDirectory() as scratch:
        runs = [('local processes', None)] + [(f'Ray ({a})', a) for a in args.ray]
        rates = {}
        reference = None
        print(f'{args.samples} windows, chunks of {args.chunk_size}, {args.workers} workers')
        for k, (name, address) in enumerate(runs):
            folder = Path(scratch) / f'run{k}'
            t0 = time.perf_counter()
            meta = generate_dataset(folder, ray_address=address, **options)
            elapsed = time.perf_counter() - t0
            data = load_dataset(folder)
            if reference is None:
                reference = data
            same = all(np.array_equal(data[key], reference[key])
                       for key in ('points', 'cost', 'lower_bound'))
            rates[name] = args.samples / elapsed
            overhead = rates[runs[0][0]] / rates[name] - 1.0
            print(f'  {name:>20}: {elapsed:7.1f} s, {rates[name]:8.1f} windows/s '
                  f'({args.samples / meta["generation_seconds"]:.1f} per worker-second), '
                  f'overhead {100 * overhead:+.1f} %, data identical: {same}', flush=True)


if __name__ == '__main__':
    main()
