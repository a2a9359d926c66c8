"""
The tune executable end to end, on tiny searches (short runs).

Their outputs, bad input refused with exit code 2 before any trial, determinism across
workers, resume, Ctrl-C.
"""

import os
import signal
import subprocess
import sys
import time

import pytest

from tde_experiments.params_file import read_params_file
from tde_experiments.tuning.cli import main

#: A tiny search: 0.3 s of the protocol per trial (~0.1 s of wall time each).
TINY = ['--law', 'tde_fuzzy', '--duration', '0.3', '--seed', '5',
        '--range', 'm_bar_scale=0.5:1.5', '--range', 'k_scale=0.5:4:log',
        '--range', 'fis.input_scale=0.02:1:log']


def test_a_tiny_search_writes_every_output(tmp_path, capsys, trial_rows):
    out = str(tmp_path / 'run')
    assert main(TINY + ['--trials', '4', '--workers', '2', '--out', out]) == 0
    captured = capsys.readouterr()
    assert 'tune: 4/4 trials' in captured.err and 'ETA' in captured.err
    assert 'best: trial' in captured.out
    assert sorted(os.listdir(out)) == ['best.yaml', 'pareto.png', 'search.yaml',
                                       'trials.csv']
    with open(os.path.join(out, 'pareto.png'), 'rb') as f:
        assert f.read(8) == b'\x89PNG\r\n\x1a\n'
    table = trial_rows(out)
    assert sorted(table) == ['0', '1', '2', '3']
    row = table['0']
    for column in ('m_bar_scale', 'm_bar.waist', 'k.elbow', 'fis.input_scale',
                   'max_error_deg.shoulder', 'effort_tv', 'stability_max', 'feasible',
                   'objective', 'steps', 's_max'):
        assert row[column] != '', column
    assert row['steps'] == '151'   # 0.3 s at 500 Hz, both ends
    assert float(row['m_bar.waist']) == float(row['m_bar_scale']) * 0.789
    best = min((r for r in table.values() if r['feasible'] == 'true'),
               key=lambda r: (float(r['objective']), int(r['trial'])))
    values = read_params_file(os.path.join(out, 'best.yaml'))
    assert values['k'] == [float(best[f'k.{j}']) for j in ('waist', 'shoulder', 'elbow')]
    assert values['fis.input_scale'] == float(best['fis.input_scale'])
    # The same search on one worker (in this process): the same trials, to the last bit.
    again = str(tmp_path / 'again')
    assert main(TINY + ['--trials', '4', '--workers', '1', '--out', again]) == 0
    assert trial_rows(again) == table


def test_resume_continues_and_gives_the_uninterrupted_result(tmp_path, capsys, trial_rows):
    out, whole = str(tmp_path / 'out'), str(tmp_path / 'whole')
    assert main(TINY + ['--trials', '2', '--workers', '1', '--out', out]) == 0
    with open(os.path.join(out, 'trials.csv'), 'a') as f:
        f.write('2,0.9')   # a row cut short by a kill
    assert main(TINY + ['--trials', '5', '--workers', '1', '--out', out]) == 2
    assert 'exists: --resume continues' in capsys.readouterr().err
    assert main(TINY + ['--trials', '5', '--workers', '1', '--out', out, '--resume']) == 0
    assert '3 trial(s) to run (2 done before)' in capsys.readouterr().err
    assert main(TINY + ['--trials', '5', '--workers', '1', '--out', whole]) == 0
    assert trial_rows(out) == trial_rows(whole)
    # Another search in the same folder is refused.
    assert main(TINY + ['--trials', '5', '--seed', '6', '--out', out, '--resume']) == 2
    assert 'holds another search (differs in: space)' in capsys.readouterr().err


def test_grid_search_and_a_trajectory_file(tmp_path, capsys, trial_rows):
    trajectory = tmp_path / 'move.yaml'
    trajectory.write_text('start: 0.1\npoints:\n'
                          '  - {positions: [0.05, 0.1, -0.05], time_from_start: 0.4}\n')
    out = str(tmp_path / 'grid')
    assert main(['--law', 'tde_tsm', '--search', 'grid', '--range', 'k_scale=0.5:2:3',
                 '--values', 'gamma=0.3,0.6', '--trajectory', str(trajectory),
                 '--workers', '1', '--out', out]) == 0
    table = trial_rows(out)
    assert len(table) == 6
    assert [(table[str(i)]['k_scale'], table[str(i)]['gamma']) for i in range(3)] == [
        ('0.5', '0.3'), ('0.5', '0.6'), ('1.25', '0.3')]
    assert table['0']['steps'] == '751'   # the trajectory's end + 1 s
    assert 'reference a trajectory file' in open(os.path.join(out, 'best.yaml')).read()


@pytest.mark.node   # the preset's controller YAML is read from the installed share
@pytest.mark.parametrize('robot, joints', [('kuka_iiwa', 7), ('panda', 7)])
def test_a_preset_is_tuned_on_its_own_joints_and_best_yaml_names_it(
        tmp_path, capsys, trial_rows, robot, joints):
    out = str(tmp_path / robot)
    assert main(['--law', 'tde_fuzzy', '--robot', robot, '--duration', '0.2', '--seed', '3',
                 '--range', 'k_scale=0.5:4:log', '--trials', '2', '--workers', '1',
                 '--out', out]) == 0
    assert f'tde_fuzzy on {robot}' in capsys.readouterr().err
    names = read_params_file(os.path.join(out, 'best.yaml'))
    assert len(names['k']) == joints
    sim = read_params_file(os.path.join(out, 'best.yaml'), 'puma_sim')
    assert sim['robot'] == robot   # demo --params takes the robot from here
    row = trial_rows(out)['0']
    # The preset's joints and M-bar, not the AT2's.
    first = "lbr_iiwa_joint_1" if robot == "kuka_iiwa" else "panda_joint1"
    assert float(row[f'max_error_deg.{first}']) < 0.05
    assert 'max_error_deg.waist' not in row


def test_no_feasible_trial_writes_no_best_yaml(tmp_path, capsys):
    out = str(tmp_path / 'none')
    assert main(TINY + ['--trials', '2', '--workers', '1', '--out', out,
                        '--max-tv', '1']) == 1
    assert 'no trial met the constraints' in capsys.readouterr().err
    assert not os.path.exists(os.path.join(out, 'best.yaml'))


@pytest.mark.parametrize('args, message', [
    (['--law', 'pid'], "unknown law 'pid': choose from tdc, tde_ivf, tde_tsm, tde_fuzzy"),
    (['--robot', 'ur5'], "unknown robot 'ur5': choose from at2, kuka_iiwa, panda"),
    (['--range', 'k_scale=2:2'], 'k_scale: empty range'),
    (['--range', 'k_scale=3:2'], 'k_scale: inverted range'),
    (['--range', 'm_bar=0:1'], 'M-bar must be > 0'),
    (['--range', 'kq=1:2'], "unknown parameter 'kq'"),
    (['--trials', '0'], '--trials must be >= 1'),
    (['--trials', '-3'], '--trials must be >= 1'),
    (['--workers', '0'], '--workers must be >= 1'),
    (['--batch-size', '0'], '--batch-size must be >= 1'),
    (['--space', '/nonexistent/space.yaml'], '--space /nonexistent/space.yaml: No such file'),
    (['--params', '/nonexistent/p.yaml'], '--params /nonexistent/p.yaml: No such file'),
    (['--trajectory', '/nonexistent/t.yaml'], '--trajectory /nonexistent/t.yaml: No such'),
    (['--sim', 'payload_mass:=20.0'], 'simulator parameters: payload_mass'),
    (['--sim', 'payload'], "--sim expected NAME:=VALUE, got 'payload'"),
    (['--duration', '0'], '--duration must be > 0 s'),
    (['--divergence-limit', '-1'], '--divergence-limit must be > 0 rad'),
    (['--max-error', '-1'], '--max-error must be a number > 0'),
    (['--scheduler', 'localhost:8786'], "expected tcp://HOST:PORT"),
    (['--scheduler', 'tcp://127.0.0.1:1', '--connect-timeout', '0.5'],
     'cannot reach the scheduler'),
])
def test_bad_input_is_refused_with_exit_code_2_before_any_trial(
        tmp_path, capsys, args, message):
    out = tmp_path / 'out'
    base = {'--law': 'tde_fuzzy', '--trials': '3', '--range': 'k_scale=0.5:2'}
    argv = list(args)
    for flag, value in base.items():
        if flag not in args:
            argv += [flag, value]
    assert main(argv + ['--out', str(out)]) == 2
    err = capsys.readouterr().err
    assert message in err, err
    assert not (out / 'trials.csv').exists()


@pytest.mark.parametrize('args, message', [
    ([], 'the search space is empty'),
    (['--range', 'k_scale=0.5:2'], '--trials N is needed for a random search'),
    (['--search', 'grid', '--range', 'k_scale=0.5:2:3', '--trials', '4'],
     '--trials 4: the grid has 3 points'),
])
def test_incomplete_searches_are_refused(tmp_path, capsys, args, message):
    assert main(['--law', 'tdc', '--out', str(tmp_path)] + args) == 2
    assert message in capsys.readouterr().err


def test_a_bad_space_file_and_params_file_are_refused(tmp_path, capsys):
    space = tmp_path / 'space.yaml'
    space.write_text('parameters: {k_scale: {low: 1, high: 2}}\nsampler: tpe\n')
    assert main(['--law', 'tdc', '--trials', '2', '--space', str(space),
                 '--out', str(tmp_path / 'a')]) == 2
    assert 'unknown key(s) sampler' in capsys.readouterr().err
    params = tmp_path / 'params.yaml'
    params.write_text('tde_fuzzy_controller: {ros__parameters: {kp: [1.0, 2.0]}}\n')
    assert main(['--law', 'tdc', '--trials', '2', '--range', 'k_scale=1:2',
                 '--params', str(params), '--out', str(tmp_path / 'b')]) == 2
    assert 'controller parameters: kp' in capsys.readouterr().err
    with pytest.raises(SystemExit) as exit_info:   # argparse: also exit code 2
        main(['--law', 'tdc', '--out', str(tmp_path), '--objective', 'speed'])
    assert exit_info.value.code == 2


def test_ctrl_c_keeps_the_finished_trials_and_resume_completes_them(tmp_path, trial_rows):
    out, whole = str(tmp_path / 'out'), str(tmp_path / 'whole')
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(p for p in sys.path if p))
    command = [sys.executable, '-m', 'tde_experiments.tuning.cli'] + TINY + [
        '--workers', '2', '--batch-size', '1']
    # Its own process group, as a terminal's Ctrl-C reaches the tool and its workers.
    proc = subprocess.Popen(command + ['--trials', '400', '--out', out], env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True)
    path = os.path.join(out, 'trials.csv')
    end = time.monotonic() + 60
    while time.monotonic() < end and proc.poll() is None:
        if os.path.exists(path) and len(open(path).readlines()) >= 4:   # 3 trials
            break
        time.sleep(0.02)
    os.killpg(proc.pid, signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert 'interrupted:' in err and '--resume runs the rest' in err
    kept = trial_rows(out)
    assert 3 <= len(kept) < 400
    # Every kept row is whole; resume runs the trials below 8 not yet done.
    assert subprocess.run(command + ['--trials', '8', '--out', out, '--resume'], env=env,
                          capture_output=True).returncode == 0
    assert subprocess.run(command + ['--trials', '8', '--out', whole], env=env,
                          capture_output=True).returncode == 0
    resumed = trial_rows(out)
    assert {k: v for k, v in resumed.items() if int(k) < 8} == trial_rows(whole)
    assert all(resumed[k] == v for k, v in kept.items())


def test_the_robots_tune_accepts_are_the_simulators_presets():
    from puma_sim_bridge.robots import PRESETS
    from tde_experiments.tuning.scenario import ROBOTS
    assert ROBOTS == PRESETS
