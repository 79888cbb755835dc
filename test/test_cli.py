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


import json
import math
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from wism_planner.cli import _write_atomically, dtp_main, plan_main
from wism_planner.dubins import dubins_length
from wism_planner.instances import random_instance, read_targets
from wism_planner.solver import DEFAULT_METHOD


def write(tmp_path, text, name='targets.txt'):
    path = tmp_path / name
    path.write_text(text, encoding='utf-8')
    return path


def test_cli_solves_and_writes_outputs(tmp_path, capsys):
    """wism-dtp prints a summary and writes a JSON record and a PNG picture."""
    targets = write(tmp_path, '0 0\n4 1\n2 5\n-1 3\n6 4\n')
    out_json = tmp_path / 'tour.json'
    out_png = tmp_path / 'tour.png'
    code = dtp_main(['--targets', str(targets), '--turning-radius', '0.8', '--json',
                     str(out_json), '--plot', str(out_png)])
    assert code == 0
    line = capsys.readouterr().out
    assert 'cost' in line and 'lower bound' in line and 'gap' in line
    record = json.loads(out_json.read_text())
    assert record['turning_radius'] == 0.8
    assert sorted(record['sequence']) == list(range(5))
    points = np.array(record['targets'])
    seq, heads = record['sequence'], record['headings']
    legs = [dubins_length((*points[seq[i]], heads[i]), (*points[seq[(i + 1) % 5]],
                          heads[(i + 1) % 5]), 0.8) for i in range(5)]
    assert sum(legs) == pytest.approx(record['cost'], rel=1e-9)
    assert record['lower_bound'] <= record['cost']
    assert out_png.read_bytes()[:8] == b'\x89PNG\r\n\x1a\n'


def test_cli_random_instance_in_file_order(capsys):
    """--random with --sequence file solves the targets in generation order."""
    assert dtp_main(['--random', '12', '--density', '2', '--seed', '4', '--sequence', 'file',
                     '--k-max', '64', '--open']) == 0
    assert '12 targets, file sequence' in capsys.readouterr().out


@pytest.mark.parametrize('args, message', [
    (['--targets', '/nonexistent/targets.txt'], 'cannot read'),
    (['--random', '0'], 'n must be a positive integer'),
    (['--random', '5', '--turning-radius', '-1'], 'turning_radius'),
    (['--random', '1099511627776'], 'not enough memory'),
])
def test_cli_bad_input_exits_2_without_traceback(args, message, capsys):
    """Bad files and arguments print the reason and exit with code 2, never a traceback."""
    # The entry points exit with what the mains return (the entry point test runs one);
    # a traceback would be an exception here.
    assert dtp_main(args) == 2
    err = capsys.readouterr().err
    assert message in err and 'Traceback' not in err


def test_cli_reports_the_bad_line(tmp_path, capsys):
    """A malformed target file is reported with its line number."""
    targets = write(tmp_path, '0 0\n1 1\n2 two\n')
    assert dtp_main(['--targets', str(targets)]) == 2
    assert f'{targets}:3' in capsys.readouterr().err


def test_cli_heading_units_are_radians(tmp_path):
    """Headings in the JSON are radians in [0, 2 pi)."""
    out_json = tmp_path / 'tour.json'
    assert dtp_main(['--random', '7', '--seed', '1', '--json', str(out_json), '--quiet']) == 0
    heads = json.loads(out_json.read_text())['headings']
    assert all(0.0 <= h < 2 * math.pi for h in heads)


def test_plan_writes_json_csv_and_picture(tmp_path, capsys):
    """wism-plan: the JSON schema, the sampled path through every target, the PNG."""
    targets = write(tmp_path, '# id x y\nid,x,y\n1, 0, 0\n2, 4, 1\n3, 2, 5\n4, -1, 3\n'
                              '5, 6, 4\n6, 3, -2\n7, 4, 1\n')
    out_json, out_csv, out_png = (tmp_path / name for name in ('t.json', 't.csv', 't.png'))
    code = plan_main(['--targets', str(targets), '--time-limit', '3', '--seed', '1',
                      '--turning-radius', '0.5', '--json', str(out_json), '--csv-path',
                      str(out_csv), '--plot', str(out_png), '--max-evaluations', '3000'])
    assert code == 0
    captured = capsys.readouterr()
    assert 'cost' in captured.out and 'lower bound' in captured.out
    assert 'target 6 duplicates target 1' in captured.err
    record = json.loads(out_json.read_text())
    for key in ('sequence', 'headings', 'cost', 'lower_bound', 'gap', 'estimate', 'elapsed',
                'method', 'turning_radius', 'time_limit', 'path'):
        assert key in record
    assert record['method'] == DEFAULT_METHOD and record['turning_radius'] == 0.5
    assert sorted(record['sequence']) == list(range(7)) and record['sequence'][0] == 0
    points = read_targets(targets)
    path = np.array(record['path'])
    for target in points:
        assert np.min(np.hypot(*(path[:, :2] - target).T)) < 1e-9
    seq, heads = record['sequence'], record['headings']
    legs = [dubins_length((*points[seq[i]], heads[i]), (*points[seq[(i + 1) % 7]],
                          heads[(i + 1) % 7]), 0.5) for i in range(7)]
    assert sum(legs) == pytest.approx(record['cost'], rel=1e-9)
    poses = np.loadtxt(out_csv, delimiter=',', skiprows=1)
    np.testing.assert_allclose(poses, path, atol=1e-8)
    assert out_png.read_bytes()[:8] == b'\x89PNG\r\n\x1a\n'


@pytest.mark.parametrize('args, message', [
    (['--targets', '/nonexistent/targets.txt'], 'cannot read'),
    (['--random', '10', '--time-limit', '0'], 'time_limit'),
    (['--random', '10', '--method', 'sa', '--samples', '0'], 'samples'),
    (['--random', '10', '--model', '/nonexistent/model.npz'], 'does not exist'),
    (['--random', '1099511627776'], 'not enough memory'),
    (['--random', '10', '--max-path-poses', '1'], '--max-path-poses'),
    (['--random', '10', '--bound', '0'], '--bound must be'),
    (['--random', '10', '--bound', '1', '--end', 'open'], 'closed tours with free headings'),
])
def test_plan_bad_input_exits_2_without_traceback(args, message, capsys):
    """wism-plan reports bad files and arguments with exit code 2, never a traceback."""
    assert plan_main(args) == 2
    err = capsys.readouterr().err
    assert message in err and 'Traceback' not in err


@pytest.mark.parametrize('main', [plan_main, dtp_main])
def test_outputs_that_cannot_be_written_are_refused_before_planning(main, tmp_path, capsys):
    """A folder or an unknown picture format as output: exit 2 at once, nothing written."""
    out = tmp_path / 'tour.json'
    for extra in (['--plot', str(tmp_path)], ['--plot', str(tmp_path / 'tour.xyz')],
                  ['--json', str(tmp_path)]):
        t0 = time.perf_counter()
        assert main(['--random', '6', '--time-limit', '5', '--quiet', *extra]) == 2
        assert time.perf_counter() - t0 < 5.0
        err = capsys.readouterr().err
        assert 'error:' in err and extra[0] in err
    assert main(['--random', '6', '--quiet', '--plot', str(tmp_path / 'tour.png'),
                 '--json', str(out)]) == 0
    assert not (tmp_path.parent / (tmp_path.name + '.png')).exists()
    if main is plan_main:
        json_out = tmp_path / 'step.json'
        assert plan_main(['--random', '6', '--quiet', '--step', 'inf', '--json',
                          str(json_out)]) == 2
        assert '--step' in capsys.readouterr().err and not json_out.exists()


def test_plan_reports_the_bad_line(tmp_path, capsys):
    """A malformed target file is reported with its line number."""
    targets = write(tmp_path, '0 0\n1 1\n2 nan\n')
    assert plan_main(['--targets', str(targets), '--quiet']) == 2
    assert f'{targets}:3' in capsys.readouterr().err


def test_a_long_tour_is_sampled_within_max_path_poses(tmp_path, capsys):
    """30 targets at +-1e6 m: the JSON path keeps to the cap, every target a pose, a warning."""
    points = np.random.default_rng(3).uniform(-1e6, 1e6, (30, 2))
    targets = write(tmp_path, '\n'.join(f'{x} {y}' for x, y in points))
    out = tmp_path / 'tour.json'
    out_csv = tmp_path / 'path.csv'
    assert plan_main(['--targets', str(targets), '--time-limit', '0.5', '--quiet', '--json',
                      str(out), '--csv-path', str(out_csv), '--max-path-poses', '2000']) == 0
    assert 'exceed --max-path-poses 2000' in capsys.readouterr().err
    path = np.array(json.loads(out.read_text())['path'])
    assert 60 <= len(path) <= 2000
    for target in points:
        assert np.min(np.hypot(*(path[:, :2] - target).T)) < 1e-6
    np.testing.assert_allclose(np.loadtxt(out_csv, delimiter=',', skiprows=1), path,
                               rtol=1e-8)


def test_a_failed_write_leaves_no_file(tmp_path):
    """A write that raises half-way leaves neither the output nor a temporary file."""
    target = tmp_path / 'out.json'

    def half(temporary):
        with open(temporary, 'w', encoding='utf-8') as stream:
            stream.write('{"sequence": [')
        raise OSError('disk full')

    with pytest.raises(OSError, match='disk full'):
        _write_atomically(target, half)
    assert list(tmp_path.iterdir()) == []
    _write_atomically(target, lambda temporary: open(temporary, 'w').write('{}'))
    assert [p.name for p in tmp_path.iterdir()] == ['out.json'] and target.read_text() == '{}'


def interrupted(command, tmp_path, signum=signal.SIGINT):
    """Run ``command`` (a wism entry point with arguments), signal it once it plans."""
    program = f'import sys; from wism_planner.cli import {command[0]}; ' \
        f'sys.exit({command[0]}({command[1:]!r}))'
    process = subprocess.Popen([sys.executable, '-c', program], stderr=subprocess.PIPE,
                               stdout=subprocess.PIPE, cwd=tmp_path)
    seen = b''
    deadline = time.monotonic() + 120
    # The progress bar draws once planning has started (after the warm-up).
    while b'best' not in seen and time.monotonic() < deadline:
        chunk = os.read(process.stderr.fileno(), 4096)
        if not chunk:
            break
        seen += chunk
    sent = time.monotonic()
    process.send_signal(signum)
    out, err = process.communicate(timeout=60)
    return process.returncode, time.monotonic() - sent, out.decode(), (seen + err).decode()


@pytest.mark.parametrize('signum', [signal.SIGINT, signal.SIGTERM], ids=['SIGINT', 'SIGTERM'])
def test_ctrl_c_keeps_the_best_tour_and_writes_the_outputs(tmp_path, signum):
    """Ctrl-C or SIGTERM while planning: the best tour is printed and written; exit 130, 143."""
    code, seconds, out, err = interrupted(
        ['plan_main', '--random', '150', '--seed', '1', '--time-limit', '60', '--json',
         'tour.json', '--plot', 'tour.png'], tmp_path, signum)
    assert code == 128 + signum and seconds < 10.0
    assert 'Traceback' not in err and 'interrupted' in err
    record = json.loads((tmp_path / 'tour.json').read_text())
    assert sorted(record['sequence']) == list(range(150))
    assert record['elapsed'] < 60 and f"cost {record['cost']:.4f} m" in out
    assert (tmp_path / 'tour.png').read_bytes()[:8] == b'\x89PNG\r\n\x1a\n'


def test_plot_history_draws_the_best_length_over_time(tmp_path, capsys):
    out = tmp_path / 'history.png'
    assert plan_main(['--random', '30', '--time-limit', '0.5', '--quiet', '--plot-history',
                      str(out)]) == 0
    assert out.read_bytes()[:8] == b'\x89PNG\r\n\x1a\n'
    assert plan_main(['--random', '30', '--quiet', '--plot-history',
                      str(tmp_path / 'h.txt')]) == 2
    assert '--plot-history' in capsys.readouterr().err


def test_both_commands_read_seeds_the_same_way(tmp_path):
    """--seed S (or --instance-seed S) gives both commands the same --random instance."""
    plan_out, dtp_out = tmp_path / 'plan.json', tmp_path / 'dtp.json'
    assert plan_main(['--random', '9', '--seed', '4', '--time-limit', '0.3', '--quiet',
                      '--json', str(plan_out)]) == 0
    assert dtp_main(['--random', '9', '--instance-seed', '4', '--quiet', '--json',
                     str(dtp_out)]) == 0
    expected = random_instance(9, 1.0, 4)
    np.testing.assert_array_equal(json.loads(dtp_out.read_text())['targets'], expected)
    plan = json.loads(plan_out.read_text())
    # The plan's path passes through every target of that instance.
    path = np.array(plan['path'])
    for target in expected:
        assert np.min(np.hypot(*(path[:, :2] - target).T)) < 1e-9


def test_module_entry_point_dispatches_to_the_three_commands():
    run = [sys.executable, '-m', 'wism_planner.cli']
    result = subprocess.run(run + ['dtp', '--random', '6', '--k-max', '16'],
                            capture_output=True, text=True, timeout=120)
    assert result.returncode == 0 and '6 targets, etsp sequence' in result.stdout
    result = subprocess.run(run, capture_output=True, text=True, timeout=120)
    assert result.returncode == 2 and '{plan,dtp,train}' in result.stderr


def test_plan_from_a_start_pose_to_an_end_pose_with_file_headings(tmp_path, capsys):
    """--start, --end and a heading column: the JSON path runs from pose to pose."""
    targets = write(tmp_path, 'x,y,heading\n0,0,0\n3,1,1.5\n-2,2,3\n1,-3,4.5\n4,4,0.3\n')
    out_json = tmp_path / 'tour.json'
    code = plan_main(['--targets', str(targets), '--heading-tolerance', '0.4',
                      '--start=-5,0,0', '--end=5,0,1', '--time-limit', '1', '--seed', '1',
                      '--json', str(out_json), '--quiet'])
    assert code == 0
    record = json.loads(out_json.read_text())
    assert record['start'] == [-5.0, 0.0, 0.0] and record['end'] == [5.0, 0.0, 1.0]
    path = np.array(record['path'])
    assert np.allclose(path[0], [-5.0, 0.0, 0.0]) and np.allclose(path[-1], [5.0, 0.0, 1.0])
    file_headings = np.array([0.0, 1.5, 3.0, 4.5, 0.3])
    offsets = np.angle(np.exp(1j * (np.array(record['headings']) -
                                    file_headings[record['sequence']])))
    assert np.all(np.abs(offsets) <= 0.4 + 1e-9)


@pytest.mark.parametrize('args, message', [
    (['--start', '0,0'], '--start must be X,Y,HEADING'),
    (['--end', 'nowhere'], '--end must be X,Y,HEADING'),
    (['--end=1,2,nan'], '--end must be X,Y,HEADING'),
    (['--heading-tolerance', '0.3'], 'needs a heading column'),
])
def test_plan_bad_vehicle_flags_exit_2(args, message, capsys):
    assert plan_main(['--random', '5', '--time-limit', '0.2', '--quiet', *args]) == 2
    assert message in capsys.readouterr().err


def test_a_header_names_the_target_columns(tmp_path):
    path = write(tmp_path, 'yaw;id;y;x\n0.5;7;2;1\n1.5;8;4;3\n')
    points, headings = read_targets(path, headings=True)
    assert points.tolist() == [[1.0, 2.0], [3.0, 4.0]]
    assert headings.tolist() == [0.5, 1.5]
    with pytest.raises(ValueError, match='each once'):
        read_targets(write(tmp_path, 'x,y,x\n1,2,3\n', 'bad.txt'))


def test_a_z_column_rides_along_to_the_csv_path(tmp_path):
    """Targets with z: the CSV path has a z column, each target's z at its row."""
    targets = write(tmp_path, 'x y z\n0 0 5\n3 1 6\n-2 2 7\n1 -3 8\n4 4 9\n')
    out_csv = tmp_path / 'path.csv'
    assert plan_main(['--targets', str(targets), '--time-limit', '0.5', '--seed', '1',
                      '--csv-path', str(out_csv), '--step', '0.05', '--quiet']) == 0
    lines = out_csv.read_text().splitlines()
    assert lines[0] == 'x,y,yaw,z'
    poses = np.loadtxt(lines[1:], delimiter=',')
    for x, y, z in np.loadtxt(str(targets), skiprows=1):
        rows = np.flatnonzero(np.hypot(poses[:, 0] - x, poses[:, 1] - y) < 1e-6)
        assert rows.size and np.allclose(poses[rows, 3], z)


@pytest.mark.parametrize('umask, mode', [(0o022, 0o644), (0o077, 0o600), (0o002, 0o664)])
def test_outputs_honour_the_umask(tmp_path, umask, mode):
    """Every file written gets the mode a plain open() would (mkstemp's 0600 used to stay)."""
    outputs = [tmp_path / name for name in ('tour.json', 'path.csv', 'tour.png')]
    previous = os.umask(umask)
    try:
        code = plan_main(['--random', '12', '--time-limit', '0.2', '--quiet', '--json',
                          str(outputs[0]), '--csv-path', str(outputs[1]), '--plot',
                          str(outputs[2])])
    finally:
        os.umask(previous)
    assert code == 0
    assert [oct(path.stat().st_mode & 0o777) for path in outputs] == [oct(mode)] * 3


def run_with_stderr(stderr, *flags, time_limit=2.0):
    program = ('import sys; from wism_planner.cli import plan_main; '
               'sys.exit(plan_main(sys.argv[1:]))')
    return subprocess.run([sys.executable, '-c', program, '--random', '60', '--time-limit',
                           str(time_limit), '--seed', '1', *flags], stdout=subprocess.DEVNULL,
                          stderr=stderr, timeout=120)


def test_progress_on_a_pipe_is_a_line_per_phase_and_none_when_quiet(tmp_path):
    log = tmp_path / 'stderr.txt'
    with open(log, 'w') as stream:
        assert run_with_stderr(stream).returncode == 0
    text = log.read_text()
    assert '\r' not in text and '\x1b' not in text
    lines = [line for line in text.splitlines() if line.startswith('planning [')]
    phases = [line.split('  ')[-1].split(':')[0] for line in lines[:-1]]
    # A line when the phase changes (the 2 s plan has no 5 s lines), then the final one.
    assert phases == [phase for k, phase in enumerate(phases) if k == 0 or
                      phase != phases[k - 1]]
    assert len(lines) >= 2 and 'cost' in lines[-1]
    with open(log, 'w') as stream:
        # (Without --quiet a plan of any budget draws at least its final line.)
        assert run_with_stderr(stream, '--quiet', time_limit=0.3).returncode == 0
    assert 'planning [' not in log.read_text()


def test_progress_on_a_terminal_redraws_one_line():
    import pty

    leader, follower = pty.openpty()
    try:
        assert run_with_stderr(follower).returncode == 0
        os.close(follower)
        follower = None
        chunks = []
        while True:
            try:
                chunk = os.read(leader, 65536)
            except OSError:
                break
            if not chunk:
                break
            chunks.append(chunk)
    finally:
        if follower is not None:
            os.close(follower)
        os.close(leader)
    text = b''.join(chunks).decode().replace('\r\n', '\n')
    # Redrawn in place: several carriage returns on one line that ends once.
    assert text.count('\r') >= 3
    assert text.count('planning [') == text.count('\r')


def test_plan_bound_says_how_far_from_optimal_the_tour_can_be(tmp_path, capsys):
    out_json = tmp_path / 'tour.json'
    assert plan_main(['--random', '12', '--seed', '1', '--time-limit', '0.5', '--bound', '1',
                      '--plot', str(tmp_path / 'tour.png'),
                      '--json', str(out_json)]) == 0
    line = capsys.readouterr().out.strip().splitlines()[-1]
    record = json.loads(out_json.read_text())
    bound = record['dtsp_lower_bound']
    # The printed figures are the tour's length, the bound and their ratio.
    assert line.startswith(f'length {record["cost"]:.4f} m, proven >= {bound["value"]:.4f} m')
    assert 0.0 < bound['value'] <= record['cost']
    assert f'at most {100 * (record["cost"] / bound["value"] - 1.0):.2f} % above optimal' in line
