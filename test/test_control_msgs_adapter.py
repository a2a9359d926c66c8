"""
The control_msgs adapter of ~/follow_joint_trajectory, against a test-only stand-in.

control_msgs is not among the PyPI wheels; test/standin/control_msgs has its
FollowJointTrajectory action and tolerance messages with jazzy's fields. It is built here
into a temporary folder (about a minute) and overlaid on the workspace for one process,
which runs the controller node and a control_msgs client in-process (standin_adapter_check.py).
"""

import json
import os
import pathlib
import shutil
import subprocess

import pytest

HERE = pathlib.Path(__file__).resolve().parent


@pytest.fixture(scope='module')
def standin(tmp_path_factory):
    """Return the install folder of the stand-in control_msgs, built once per module."""
    if shutil.which('colcon') is None:
        pytest.fail('colcon is needed: run the system tests through tools/ws_env.sh')
    root = tmp_path_factory.mktemp('standin')
    shutil.copytree(HERE / 'standin' / 'control_msgs', root / 'src' / 'control_msgs')
    done = subprocess.run(['colcon', 'build', '--base-paths', 'src',
                           '--event-handlers', 'console_cohesion-'],
                          cwd=root, capture_output=True, text=True, timeout=900)
    assert done.returncode == 0, done.stdout[-4000:] + done.stderr[-4000:]
    return root / 'install'


def _check(install, *kinds) -> dict:
    script = (f'source {install}/local_setup.bash && exec python '
              f'{HERE / "standin_adapter_check.py"} {" ".join(kinds)}')
    done = subprocess.run(['bash', '-c', script], capture_output=True, text=True,
                          timeout=300, env={**os.environ})
    assert done.returncode == 0, done.stdout[-4000:] + done.stderr[-4000:]
    return json.loads(done.stdout.strip().splitlines()[-1])


def test_where_control_msgs_imports_its_type_is_served_from_the_same_server(standin):
    out = _check(standin, 'auto', 'control_msgs', 'tde_msgs')
    for kind in ('auto', 'control_msgs'):
        seen = out[kind]
        assert seen['served'] == 'control_msgs/action/FollowJointTrajectory'
        assert seen['goal']['succeeded'], seen
        assert seen['goal']['error_code'] == 0 and seen['goal']['type'].startswith(
            'control_msgs.action')
        refused = seen['refused']
        assert not refused['succeeded'] and refused['error_code'] == -2   # INVALID_JOINTS
        assert "unknown joints ['wrist']" in refused['error_string']
    # Asked for by name, the mirror is served even where control_msgs is installed.
    assert out['tde_msgs']['served'] == 'tde_msgs/action/FollowJointTrajectory'
