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


"""Command-line tools; ``wism-dtp`` solves the Dubins Touring Problem for one sequence."""

import argparse
import json
import sys

import numpy as np

from .dtp import solve_dtp
from .etsp import etsp_sequence
from .instances import random_instance, read_targets, TargetFileError


def _targets_arguments(parser):
    source = parser.add_mutually_exclusive_group(required=True)
    source.add_argument('--targets', metavar='FILE',
                        help='target file: rows "x y" or "id x y" (comma or space separated)')
    source.add_argument('--random', type=int, metavar='N',
                        help="N random targets in the paper's square of side sqrt(N / density)")
    parser.add_argument('--density', type=float, default=1.0,
                        help='targets per square turning radius for --random (default 1.0)')
    parser.add_argument('--seed', type=int, default=0, help='seed for --random (default 0)')


def _load_targets(args):
    if args.targets is not None:
        return read_targets(args.targets)
    return random_instance(args.random, args.density, args.seed) * args.turning_radius


def dtp_parser() -> argparse.ArgumentParser:
    """Return the argument parser of ``wism-dtp``."""
    parser = argparse.ArgumentParser(
        prog='wism-dtp',
        description='Find the headings of a Dubins tour through targets in a given order '
                    '(IRIS) and print its length, a lower bound and the gap.')
    _targets_arguments(parser)
    parser.add_argument('--sequence', choices=('etsp', 'file'), default='etsp',
                        help='visiting order: a near-optimal Euclidean TSP tour (default) or '
                             'the order of the targets')
    parser.add_argument('--turning-radius', type=float, default=1.0,
                        help='minimum turning radius in metres (default 1.0)')
    parser.add_argument('--k-max', type=int, default=1024,
                        help='finest heading resolution, intervals per circle (default 1024)')
    parser.add_argument('--gap-tolerance', type=float, default=1e-3,
                        help='stop at this relative gap; 0 refines to k-max (default 0.001)')
    parser.add_argument('--time-limit', type=float, default=None,
                        help='wall-clock budget in seconds (default: none)')
    parser.add_argument('--open', action='store_true',
                        help='open tour: no closing maneuver, free end headings')
    parser.add_argument('--plot', metavar='OUT.png', help='write a picture of the tour')
    parser.add_argument('--json', metavar='OUT', help='write the solution as JSON')
    parser.add_argument('--quiet', action='store_true', help='print nothing on success')
    return parser


def dtp_main(argv=None) -> int:
    """Entry point of ``wism-dtp``; returns the exit code (2 on bad input)."""
    parser = dtp_parser()
    args = parser.parse_args(argv)
    try:
        points = _load_targets(args)
        sequence = etsp_sequence(points) if args.sequence == 'etsp' else np.arange(len(points))
        solution = solve_dtp(points, sequence, turning_radius=args.turning_radius,
                             closed=not args.open, k_max=args.k_max,
                             gap_tolerance=args.gap_tolerance, time_limit=args.time_limit)
    except (TargetFileError, ValueError) as error:
        print(f'wism-dtp: error: {error}', file=sys.stderr)
        return 2
    line = (f'{len(points)} targets, {args.sequence} sequence: cost {solution.cost:.4f} m, '
            f'lower bound {solution.lower_bound:.4f} m, gap {100 * solution.gap:.3f} %, '
            f'{solution.elapsed:.3f} s (stopped on {solution.stop_reason})')
    try:
        if args.json:
            record = {
                'targets': points.tolist(),
                'sequence': solution.sequence.tolist(),
                'headings': solution.headings.tolist(),
                'cost': solution.cost,
                'lower_bound': solution.lower_bound,
                'gap': solution.gap,
                'closed': solution.closed,
                'turning_radius': solution.turning_radius,
                'k_max': args.k_max,
                'resolution': solution.resolution,
                'iterations': solution.iterations,
                'elapsed': solution.elapsed,
                'stop_reason': solution.stop_reason,
            }
            with open(args.json, 'w', encoding='utf-8') as stream:
                json.dump(record, stream, indent=1)
        if args.plot:
            from .plotting import plot_tour

            title = (f'{len(points)} targets, rho = {solution.turning_radius:g} m: '
                     f'cost {solution.cost:.2f} m, lower bound {solution.lower_bound:.2f} m, '
                     f'gap {100 * solution.gap:.2f} %')
            plot_tour(args.plot, points, solution.sequence, solution.headings,
                      solution.turning_radius, title, closed=solution.closed)
    except OSError as error:
        print(f'wism-dtp: error: cannot write output: {error}', file=sys.stderr)
        return 2
    if not args.quiet:
        print(line)
    return 0


if __name__ == '__main__':
    sys.exit(dtp_main())
