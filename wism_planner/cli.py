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
Command-line tools.

``wism-plan`` plans a Dubins tour (the sequence and the headings); ``wism-dtp``
solves the Dubins Touring Problem for one sequence; ``wism-train`` makes surrogate
training data and fits the window-cost model.
"""

import argparse
from contextlib import contextmanager
import json
import math
import os
from pathlib import Path
import signal
import sys
import tempfile

import numpy as np

from .dtp import IrisParameters, solve_dtp
from .etsp import etsp_sequence
from .instances import random_instance, read_targets, TargetFileError
from .problem import Problem, tolerance_intervals
from .validation import check_positive_number


def _targets_arguments(parser, seed_help):
    """Add the target source of both commands: a file or the paper's random instance."""
    source = parser.add_mutually_exclusive_group(required=True)
    source.add_argument('--targets', metavar='FILE',
                        help='target file: rows "x y" or "id x y" (comma or space separated, '
                             '# comments, optional header)')
    source.add_argument('--random', type=int, metavar='N',
                        help="N random targets in the paper's square of side sqrt(N / density)")
    parser.add_argument('--density', type=float, default=1.0,
                        help='targets per square turning radius for --random (default 1.0)')
    parser.add_argument('--seed', type=int, default=None, help=seed_help)
    parser.add_argument('--instance-seed', type=int, default=None,
                        help='seed of --random (default: --seed, else 0)')


def _instance_seed(args):
    """--instance-seed, else --seed, else 0: the same instance for the same numbers."""
    if args.instance_seed is not None:
        return args.instance_seed
    return args.seed or 0


# What matplotlib's Agg canvas writes (the file's suffix picks the format).
_PLOT_FORMATS = ('.png', '.pdf', '.svg', '.svgz', '.ps', '.eps', '.jpg', '.jpeg', '.tif',
                 '.tiff', '.webp', '.pgf', '.raw', '.rgba')


def _check_outputs(args) -> None:
    """Raise ValueError for output paths that would fail only after planning."""
    for flag, name in (('--plot', 'plot'), ('--json', 'json'), ('--csv-path', 'csv_path'),
                       ('--plot-history', 'plot_history')):
        value = getattr(args, name, None)
        if value is not None and Path(value).is_dir():
            raise ValueError(f'{flag} {value} is a folder; give a file name')
    for flag, name in (('--plot', 'plot'), ('--plot-history', 'plot_history')):
        value = getattr(args, name, None)
        if value is not None and Path(value).suffix.lower() not in _PLOT_FORMATS:
            raise ValueError(f'{flag} {value}: the file name must end in one of '
                             f'{", ".join(_PLOT_FORMATS)}')


def _load_targets(args, seed):
    if args.targets is not None:
        return read_targets(args.targets)
    return random_instance(args.random, args.density, seed) * args.turning_radius


def _pose(text, flag):
    """Return 'X,Y,HEADING' as a tuple of floats; ValueError naming ``flag``."""
    try:
        values = tuple(float(v) for v in text.split(','))
    except ValueError:
        values = ()
    if len(values) != 3 or not all(math.isfinite(v) for v in values):
        raise ValueError(f'{flag} must be X,Y,HEADING (metres, metres, radians); got {text!r}')
    return values


def _initial(path, points):
    """Return the --initial JSON record; ValueError unless it is ours and shares a target."""
    from .replan import initial_order

    try:
        with open(path, encoding='utf-8') as stream:
            record = json.load(stream)
        if not isinstance(record, dict):
            raise ValueError('not a JSON object')
        _, _, matched = initial_order(Problem(np.asarray(points)[:, :2]), record)
    except (OSError, ValueError) as error:
        raise ValueError(f'--initial {path}: not a wism-plan --json record ({error})') from None
    if not matched:
        raise ValueError(f'--initial {path}: its tour visits none of these targets')
    return record


def _vehicle(args, points_and_headings):
    """Return (points, start, end, heading_intervals) from the vehicle's flags."""
    points, headings = points_and_headings
    start = None if args.start is None else _pose(args.start, '--start')
    end = args.end if args.end in ('closed', 'open') else _pose(args.end, '--end')
    tolerance = args.heading_tolerance
    if tolerance is not None and not (math.isfinite(tolerance) and tolerance >= 0):
        raise ValueError(f'--heading-tolerance must be a non-negative number of radians; got '
                         f'{tolerance}')
    if tolerance is not None and headings is None:
        raise ValueError('--heading-tolerance needs a heading column in --targets (a header '
                         'row naming x, y and heading)')
    intervals = None
    if headings is not None:
        tolerance = tolerance or 0.0
        intervals = tolerance_intervals(headings, tolerance)
    return points, start, end, intervals


# Exit status after Ctrl-C (128 + SIGINT), as shells report it.
_INTERRUPTED = 130


class _Interrupt:
    """
    Ctrl-C (SIGINT) or SIGTERM as a stop request while planning, a KeyboardInterrupt before.

    ``should_stop`` turns True on the first signal once ``planning`` is set, so the
    planner returns its best tour; a second one interrupts at once.  ``exit_code`` is
    what a shell reports for the signal (130, 143).
    """

    def __init__(self):
        self.planning = False
        self.requested = False
        self.exit_code = _INTERRUPTED

    def should_stop(self) -> bool:
        return self.requested

    def _handle(self, signum, frame):
        self.exit_code = 128 + signum
        if self.planning and not self.requested:
            self.requested = True
            return
        raise KeyboardInterrupt

    @contextmanager
    def installed(self):
        previous = {signum: signal.signal(signum, self._handle)
                    for signum in (signal.SIGINT, signal.SIGTERM)}
        try:
            yield self
        finally:
            for signum, handler in previous.items():
                signal.signal(signum, handler)


def _write_atomically(path, write) -> None:
    """
    Call ``write(temporary path)``, then move the file to ``path``.

    A failed write (a full disk, a bad format) leaves no partial or empty file; the
    temporary file keeps ``path``'s suffix, which picks matplotlib's format.
    """
    path = Path(path)
    fd, temporary = tempfile.mkstemp(dir=path.parent if str(path.parent) else '.',
                                     prefix=f'.{path.name}.', suffix=path.suffix)
    os.close(fd)
    # mkstemp's file is 0600 whatever the umask, and the rename keeps it: give it the mode
    # a plain open() would.
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(temporary, 0o666 & ~umask)
    try:
        write(temporary)
        os.replace(temporary, path)
    except BaseException:
        Path(temporary).unlink(missing_ok=True)
        raise


def _write_json(path, record) -> None:
    def write(temporary):
        with open(temporary, 'w', encoding='utf-8') as stream:
            json.dump(record, stream, indent=1)

    _write_atomically(path, write)


def dtp_parser() -> argparse.ArgumentParser:
    """Return the argument parser of ``wism-dtp``."""
    parser = argparse.ArgumentParser(
        prog='wism-dtp',
        description='Find the headings of a Dubins tour through targets in a given order '
                    '(IRIS) and print its length, a lower bound and the gap.')
    _targets_arguments(parser, 'seed of --random (IRIS itself is deterministic)')
    parser.add_argument('--sequence', choices=('etsp', 'file'), default='etsp',
                        help='visiting order: a near-optimal Euclidean TSP tour (default) or '
                             'the order of the targets')
    parser.add_argument('--turning-radius', type=float, default=1.0,
                        help='minimum turning radius in metres (default 1.0)')
    parser.add_argument('--k-max', type=int, default=IrisParameters.k_max,
                        help='finest heading resolution, intervals per circle (default '
                             f'{IrisParameters.k_max})')
    parser.add_argument('--gap-tolerance', type=float, default=IrisParameters.gap_tolerance,
                        help='stop at this relative gap; 0 refines to k-max (default '
                             f'{IrisParameters.gap_tolerance:g})')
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
    interrupt = _Interrupt()
    try:
        with interrupt.installed():
            _check_outputs(args)
            points = _load_targets(args, _instance_seed(args))
            sequence = etsp_sequence(points) if args.sequence == 'etsp' else \
                np.arange(len(points))
            interrupt.planning = True
            solution = solve_dtp(points, sequence, turning_radius=args.turning_radius,
                                 closed=not args.open, k_max=args.k_max,
                                 gap_tolerance=args.gap_tolerance, time_limit=args.time_limit,
                                 should_stop=interrupt.should_stop)
    except (TargetFileError, ValueError) as error:
        print(f'wism-dtp: error: {error}', file=sys.stderr)
        return 2
    except MemoryError:
        print('wism-dtp: error: not enough memory for this many targets', file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print('wism-dtp: interrupted', file=sys.stderr)
        return interrupt.exit_code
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
            _write_json(args.json, record)
        if args.plot:
            from .plotting import plot_tour

            title = (f'{len(points)} targets, rho = {solution.turning_radius:g} m: '
                     f'cost {solution.cost:.2f} m, lower bound {solution.lower_bound:.2f} m, '
                     f'gap {100 * solution.gap:.2f} %')
            _write_atomically(args.plot, lambda temporary: plot_tour(
                temporary, points, solution.sequence, solution.headings,
                solution.turning_radius, title, closed=solution.closed))
    except OSError as error:
        print(f'wism-dtp: error: cannot write output: {error}', file=sys.stderr)
        return 2
    if not args.quiet:
        print(line)
    if interrupt.requested:
        print('wism-dtp: interrupted: the best headings so far', file=sys.stderr)
        return interrupt.exit_code
    return 0


# Poses in a sampled path at most, by default: 1e6 rows are about 60 MB of JSON.
_MAX_PATH_POSES = 1_000_000


def _planner_options(parser):
    """Add a flag for every option of plan_tour, from its declaration (default: unset)."""
    from .parameters import PlanParameters
    from .validation import Flag, Interval

    group = parser.add_argument_group(
        'planner options', 'each applies to the methods that read it (with --seed and '
        '--max-generations or --max-evaluations a run is reproducible)')
    for name, declared in PlanParameters.declared().items():
        flag = '--' + name.replace('_', '-')
        description = declared.metadata['description']
        constraint = declared.metadata['constraint']
        if name == 'model':
            group.add_argument(flag, metavar='FILE.npz',
                               help='surrogate model file (default: the shipped one)')
        elif isinstance(constraint, Flag):
            group.add_argument(flag, action='store_true', default=None, help=description)
        elif isinstance(constraint, Interval):
            default = {None: 'none'}.get(declared.default, declared.default)
            group.add_argument(flag, type=constraint.kind,
                               help=f'{description} (default {default})')
        else:
            raise TypeError(f'no flag for the option {name!r}')


def plan_parser() -> argparse.ArgumentParser:
    """Return the argument parser of ``wism-plan``."""
    from .parameters import DEFAULT_METHOD, DEFAULT_TIME_LIMIT, METHODS

    parser = argparse.ArgumentParser(
        prog='wism-plan',
        description='Plan a short Dubins path through targets (a closed tour by default, or '
                    "from the vehicle's start pose to an end) with WiSM-EA by default, and "
                    'print its length, the lower bound for its sequence and the gap.')
    _targets_arguments(parser, 'seed of the planner, and of --random unless --instance-seed '
                               'is given (default: a random planner, instance seed 0)')
    parser.add_argument('--time-limit', type=float, default=DEFAULT_TIME_LIMIT,
                        help='total budget in seconds, final headings included (default '
                             f'{DEFAULT_TIME_LIMIT:g})')
    parser.add_argument('--turning-radius', type=float, default=1.0,
                        help='minimum turning radius in metres (default 1.0)')
    parser.add_argument('--method', choices=METHODS, default=DEFAULT_METHOD,
                        help=f'planner (default {DEFAULT_METHOD})')
    parser.add_argument('--start', metavar='X,Y,HEADING', default=None,
                        help="the vehicle's pose (m, m, rad) where the path begins (default: "
                             'none, a tour through the targets)')
    parser.add_argument('--end', metavar='closed|open|X,Y,HEADING', default='closed',
                        help='closed: back to the start pose (without one, a closed tour); '
                             'open: end at the last target; a pose: end there (default closed)')
    parser.add_argument('--initial', metavar='PREVIOUS.json', default=None,
                        help='replan from an earlier --json output: its order of the targets '
                             'both share, the new ones inserted where they cost least')
    parser.add_argument('--heading-tolerance', type=float, metavar='RAD', default=None,
                        help="each target's heading from the targets file's heading column "
                             'may be off by this much (default 0: fixed; pi or more: free)')
    _planner_options(parser)
    parser.add_argument('--bound', type=float, metavar='SECONDS', default=None,
                        help='after planning, spend SECONDS on a proven lower bound for every '
                        'closed tour through the targets (free headings, no poses) and print '
                        'how far from optimal the tour can be')
    parser.add_argument('--step', type=float, default=None,
                        help='spacing of the sampled path in metres (default 0.1 turning '
                             'radius)')
    parser.add_argument('--max-path-poses', type=int, default=_MAX_PATH_POSES,
                        help='most poses in the sampled path of --json and --csv-path; a '
                             f'coarser step keeps a longer tour within it (default '
                             f'{_MAX_PATH_POSES})')
    parser.add_argument('--json', metavar='OUT', help='write the tour as JSON')
    parser.add_argument('--plot', metavar='OUT.png', help='write a picture of the tour')
    parser.add_argument('--csv-path', metavar='OUT', help='write the sampled poses x,y,yaw')
    parser.add_argument('--plot-history', metavar='OUT.png',
                        help="write a picture of the best tour's length against time")
    parser.add_argument('--quiet', action='store_true', help='no progress bar, no summary')
    return parser


def plan_main(argv=None) -> int:
    """Entry point of ``wism-plan``; returns the exit code (2 on bad input)."""
    from .bound import dtsp_lower_bound
    from .progress import ProgressBar
    from .solver import check_plan_options, plan_tour, PlanParameters, warm_up
    from .surrogate import ModelFileError

    args = plan_parser().parse_args(argv)
    budget = args.time_limit if args.time_limit and args.time_limit > 0 else 1.0
    bar = ProgressBar(budget, 'planning', 's', enabled=not args.quiet, show_rate=False)
    state = {'last': None}

    def on_progress(event):
        state['last'] = event
        estimate = '' if math.isnan(event.best_estimate) else \
            f', estimate {event.best_estimate:.3f} m, generation {event.generation}'
        bar.move_to(min(event.elapsed, bar.total),
                    f'{event.phase}: best {event.best_cost:.3f} m{estimate}', stage=event.phase)

    options = {name: getattr(args, name) for name in PlanParameters.declared()
               if getattr(args, name) is not None}
    interrupt = _Interrupt()
    try:
        with interrupt.installed():
            check_positive_number(args.time_limit, 'time_limit')
            check_plan_options(args.method, options=options)
            loaded = read_targets(args.targets, headings=True) if args.targets is not None \
                else (_load_targets(args, _instance_seed(args)), None)
            points, start, end, intervals = _vehicle(args, loaded)
            initial = None if args.initial is None else _initial(args.initial, points)
            _check_outputs(args)
            if args.step is not None and not (args.step > 0 and math.isfinite(args.step)):
                raise ValueError(f'--step must be a positive number of metres; got '
                                 f'{args.step}')
            if args.max_path_poses < 2:
                raise ValueError(f'--max-path-poses must be at least 2; got '
                                 f'{args.max_path_poses}')
            step = args.step if args.step is not None else 0.1 * args.turning_radius
            if args.bound is not None:
                check_positive_number(args.bound, '--bound')
                if not Problem(points, args.turning_radius, start, end, intervals).plain:
                    raise ValueError('--bound bounds closed tours with free headings only '
                                     '(no --start, --end or target headings)')
            # Kernels compile (first run) or load from numba's cache outside the budget.
            warm_up(args.method, args.model)
            interrupt.planning = True
            tour = plan_tour(points, time_limit=args.time_limit,
                             turning_radius=args.turning_radius, start=start, end=end,
                             heading_intervals=intervals, initial=initial,
                             method=args.method,
                             seed=args.seed, on_progress=on_progress,
                             should_stop=interrupt.should_stop, **options)
            proven = None
            if args.bound is not None and not interrupt.requested:
                proven = dtsp_lower_bound(points, time_limit=args.bound,
                                          turning_radius=args.turning_radius,
                                          should_stop=interrupt.should_stop)
    except (TargetFileError, ModelFileError, ValueError, MemoryError,
            KeyboardInterrupt) as error:
        bar.enabled = bar.enabled and state['last'] is not None
        bar.close()
        if isinstance(error, KeyboardInterrupt):
            print('wism-plan: interrupted before planning', file=sys.stderr)
            return interrupt.exit_code
        if isinstance(error, MemoryError):
            error = 'not enough memory for this many targets'
        print(f'wism-plan: error: {error}', file=sys.stderr)
        return 2
    bar.move_to(min(tour.elapsed, bar.total))
    bar.close(f'cost {tour.cost:.3f} m')
    path_step = tour.path_step(step, args.max_path_poses)
    if (args.json or args.csv_path) and path_step != step:
        print(f'warning: the path of the {tour.cost:.1f} m tour at --step {step:g} m would '
              f'exceed --max-path-poses {args.max_path_poses}; sampled every '
              f'{path_step:.4g} m', file=sys.stderr)
    try:
        if args.json:
            record = tour.to_dict(step=path_step)
            if proven is not None:
                record['dtsp_lower_bound'] = {
                    'value': proven.value, 'method': proven.method, 'levels': proven.levels,
                    'nodes': proven.nodes, 'stop_reason': proven.stop_reason,
                    'elapsed': proven.elapsed, 'gap': proven.gap(tour.cost)}
            _write_json(args.json, record)
        if args.csv_path:
            poses = tour.sample(path_step)
            columns = 'x,y,yaw,z' if poses.shape[1] > 3 else 'x,y,yaw'
            _write_atomically(args.csv_path, lambda temporary: np.savetxt(
                temporary, poses, delimiter=',', header=columns, comments='', fmt='%.9g'))
        if args.plot:
            from .plotting import plot_tour

            bound = '' if np.isnan(tour.lower_bound) else \
                f', lower bound {tour.lower_bound:.2f} m, gap {100 * tour.gap:.2f} %'
            title = (f'{args.method}: {len(points)} targets, rho = {tour.turning_radius:g} m\n'
                     f'cost {tour.cost:.2f} m{bound}')
            _write_atomically(args.plot, lambda temporary: plot_tour(
                temporary, tour.points, tour.sequence, tour.headings, tour.turning_radius,
                title, tour=tour))
        if args.plot_history:
            from .plotting import plot_history

            _write_atomically(args.plot_history, lambda temporary: plot_history(
                temporary, tour.history, f'{args.method}: {len(points)} targets, best tour '
                f'over time', tour.lower_bound))
    except OSError as error:
        print(f'wism-plan: error: cannot write output: {error}', file=sys.stderr)
        return 2
    if not args.quiet:
        for duplicate, kept in tour.merged:
            print(f'note: target {duplicate} duplicates target {kept}; visited together',
                  file=sys.stderr)
        for warning in tour.warnings:
            print(f'warning: {warning}', file=sys.stderr)
        print(tour.summary())
        if proven is not None:
            print(f'length {tour.cost:.4f} m, proven >= {proven.value:.4f} m, at most '
                  f'{100 * proven.gap(tour.cost):.2f} % above optimal ({proven.method}, '
                  f'{proven.levels} levels, {proven.nodes} heading intervals, '
                  f'{proven.elapsed:.1f} s, {proven.stop_reason})')
    if interrupt.requested:
        print('wism-plan: interrupted: the best tour so far', file=sys.stderr)
        return interrupt.exit_code
    return 0


def _hidden_sizes(text):
    try:
        sizes = tuple(int(v) for v in text.split(','))
    except ValueError:
        raise argparse.ArgumentTypeError(f'expected comma-separated integers, got {text!r}')
    if not sizes or min(sizes) < 1:
        raise argparse.ArgumentTypeError(f'hidden sizes must be positive, got {text!r}')
    return sizes


def train_parser() -> argparse.ArgumentParser:
    """Return the argument parser of ``wism-train``."""
    from .surrogate import FEATURE_SETS, TARGETS
    from .training import DISTRIBUTIONS, LABEL_IRIS

    parser = argparse.ArgumentParser(
        prog='wism-train',
        description='Make training data for the windowing surrogate model and fit it.')
    commands = parser.add_subparsers(dest='command', required=True)
    data = commands.add_parser(
        'dataset', help='label random windows with open IRIS (resumable)',
        description='Write windows of w + 1 random points labelled with their open-DTP cost '
                    '(open IRIS) to a folder of chunk files; running it again on the same '
                    'folder finishes an interrupted run.')
    data.add_argument('folder', help='output folder (created)')
    data.add_argument('--samples', type=int, required=True, help='number of windows')
    data.add_argument('--seed', type=int, default=0, help='random seed (default 0)')
    data.add_argument('--distribution', choices=DISTRIBUTIONS, default='normal',
                      help="window points: 'normal' = i.i.d. N(0, 1) coordinates (the "
                           "paper's, default); 'log-scale' = N(0, s^2), s log-uniform in "
                           '[0.1, 10]')
    data.add_argument('--window-size', type=int, default=3, help='w (default 3)')
    data.add_argument('--chunk-size', type=int, default=2000,
                      help='windows per chunk file (default 2000)')
    data.add_argument('--workers', type=int, default=None,
                      help='worker processes (default: one per core); with --ray local, '
                           'the CPUs of the local Ray instance')
    data.add_argument('--ray', metavar='ADDRESS', default=None,
                      help="label on Ray (pip install -e '.[ray]'): 'local' starts Ray on "
                           "this machine, 'auto' joins the cluster this machine is part of, "
                           "'ray://HOST:PORT' connects as a Ray Client; the same data as "
                           'without')
    data.add_argument('--k-max', type=int, default=LABEL_IRIS.k_max,
                      help=f'IRIS k_max (default {LABEL_IRIS.k_max})')
    data.add_argument('--gap-tolerance', type=float, default=LABEL_IRIS.gap_tolerance,
                      help=f'IRIS gap tolerance (default {LABEL_IRIS.gap_tolerance:g})')
    data.add_argument('--quiet', action='store_true', help='no progress bar')
    fit = commands.add_parser(
        'fit', help='train the MLP (needs PyTorch)',
        description='Train the window-cost MLP on one or more datasets; writes the model '
                    '(.npz) and its model card (.json and .md next to it).')
    fit.add_argument('model', metavar='OUT.npz', help='model file to write')
    fit.add_argument('--data', nargs='+', required=True, metavar='FOLDER',
                     help='dataset folders made by "wism-train dataset"')
    fit.add_argument('--features', choices=FEATURE_SETS, default='invariant',
                     help='model inputs (default invariant; paper = raw coordinates)')
    fit.add_argument('--target', choices=TARGETS, default='residual',
                     help='regression target (default residual; paper = cost)')
    fit.add_argument('--hidden', type=_hidden_sizes, default=(64, 64, 64),
                     help='hidden layer widths, e.g. 256,256,256 (default 64,64,64)')
    fit.add_argument('--learning-rate', type=float, default=1e-3, help='Adam lr (default 1e-3)')
    fit.add_argument('--batch-size', type=int, default=512, help='batch size (default 512)')
    fit.add_argument('--max-epochs', type=int, default=500, help='epoch cap (default 500)')
    fit.add_argument('--patience', type=int, default=10,
                     help='stop after this many epochs without improvement (default 10)')
    fit.add_argument('--seed', type=int, default=0, help='random seed (default 0)')
    fit.add_argument('--threads', type=int, default=None, help='torch threads')
    fit.add_argument('--quiet', action='store_true', help='no per-epoch lines')
    return parser


def train_main(argv=None) -> int:
    """Entry point of ``wism-train``; returns the exit code (2 on bad input)."""
    from .training import (ChunkFailure, fit_model, generate_dataset, load_dataset,
                           write_model_card)

    args = train_parser().parse_args(argv)
    try:
        if args.command == 'dataset':
            meta = generate_dataset(args.folder, args.samples, seed=args.seed,
                                    distribution=args.distribution,
                                    window_size=args.window_size, chunk_size=args.chunk_size,
                                    workers=args.workers, k_max=args.k_max,
                                    gap_tolerance=args.gap_tolerance, progress=not args.quiet,
                                    ray_address=args.ray)
            if not args.quiet:
                print(f'{meta["samples"]} windows in {args.folder} '
                      f'({meta["generation_seconds"]:.0f} s of worker time)')
            return 0
        datasets = [load_dataset(folder) for folder in args.data]
        model, report = fit_model(datasets, features=args.features, target=args.target,
                                  hidden_sizes=args.hidden, learning_rate=args.learning_rate,
                                  batch_size=args.batch_size, max_epochs=args.max_epochs,
                                  patience=args.patience, seed=args.seed,
                                  threads=args.threads, progress=not args.quiet)
        model.save(args.model)
        write_model_card(Path(args.model).with_suffix('.json'), report)
    except (ValueError, ImportError, OSError) as error:
        print(f'wism-train: error: {error}', file=sys.stderr)
        return 2
    except ChunkFailure as error:
        print(f'wism-train: {error}', file=sys.stderr)
        return 1
    val = report['validation']
    if not args.quiet:
        print(f'{args.model}: validation MSE {val["mse_standardized_target"]:.3e} '
              f'(standardized target), {val["mse_standardized_cost"]:.3e} (standardized '
              f'cost), mean relative error {100 * val["mean_relative_error"]:.2f} %')
    return 0


COMMANDS = {'plan': plan_main, 'dtp': dtp_main, 'train': train_main}


def main(argv=None) -> int:
    """``python -m wism_planner.cli plan|dtp|train ...``: the three commands."""
    argv = sys.argv[1:] if argv is None else list(argv)
    if not argv or argv[0] not in COMMANDS:
        print('usage: python -m wism_planner.cli {plan,dtp,train} ...  (the same as wism-plan, '
              'wism-dtp and wism-train)', file=sys.stderr)
        return 0 if argv[:1] in (['-h'], ['--help']) else 2
    return COMMANDS[argv[0]](argv[1:])


if __name__ == '__main__':
    sys.exit(main())
