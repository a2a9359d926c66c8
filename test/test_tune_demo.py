"""
``tune``'s best trial, rerun over ROS by ``demo --params best.yaml``, gives the same figures.

The trial ran in one process (the simulator's model and the controller's core stepped in
one loop); the demo runs the simulator and the controller nodes in lockstep over DDS. Same
physics, same control path, same parameters: the figures must be equal to the last bit (RMS,
max and true max error, torque TV per joint, the largest ||I - M^-1 Mbar||, the steps), on
the AT2 and on a 7-joint preset.
"""

import csv
import json
import os
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _exe(name: str) -> str:
    path = ROOT / 'install' / 'tde_experiments' / 'lib' / 'tde_experiments' / name
    assert path.is_file(), f'{path}: build the workspace first'
    return str(path)


@pytest.mark.parametrize('robot', ['at2', 'kuka_iiwa'])
def test_demo_reproduces_the_best_trial_to_the_bit(tmp_path, robot):
    # On the iiwa, demo takes the robot from best.yaml's puma_sim section (no --robot).
    out = tmp_path / 'tune'
    tune = subprocess.run(
        [_exe('tune'), '--law', 'tde_fuzzy', '--robot', robot, '--trials', '3', '--seed', '11',
         '--workers', '1', '--duration', '2', '--range', 'm_bar_scale=0.6:1.4',
         '--range', 'k_scale=0.5:3:log', '--range', 'fis.input_scale=0.05:1:log',
         '--range', 'kp=80:140', '--out', str(out)],
        capture_output=True, text=True, timeout=300)
    assert tune.returncode == 0, tune.stdout + tune.stderr
    with open(out / 'trials.csv', newline='') as f:
        rows = list(csv.DictReader(f))
    best = min((r for r in rows if r['feasible'] == 'true'),
               key=lambda r: (float(r['objective']), int(r['trial'])))
    figures = tmp_path / 'demo.json'
    demo = subprocess.run([_exe('demo'), '--params', str(out / 'best.yaml'), '--duration', '2',
                           '--json', str(figures)], capture_output=True, text=True,
                          timeout=300, env=dict(os.environ))
    assert demo.returncode == 0, demo.stdout + demo.stderr
    summary = json.loads(figures.read_text())
    assert summary['law'] == 'tde_fuzzy' and summary['robot'] == robot
    assert summary['steps'] == int(best['steps'])
    for joint, measured in summary['joints'].items():
        for metric in ('rms_error_deg', 'max_error_deg', 'max_true_error_deg', 'effort_tv'):
            assert measured[metric] == float(best[f'{metric}.{joint}']), (joint, metric)
    assert summary['stability_measure_max'] == float(best['stability_max'])


def test_demo_refuses_two_different_robots():
    demo = subprocess.run([_exe('demo'), '--robot', 'at2', '--sim', 'robot:=kuka_iiwa',
                           '--duration', '0.1'], capture_output=True, text=True, timeout=60)
    assert demo.returncode == 2
    assert '--robot at2, but the simulator robot is kuka_iiwa' in demo.stderr
