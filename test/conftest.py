"""Shared fixtures of the system tests: the workspace must be built and sourced."""

import glob
import os

import pytest
import yaml


def _installed_parameters(package: str, file: str, node: str) -> dict:
    """Return the ros__parameters of ``node`` in the installed ``package`` config ``file``."""
    from ament_index_python.packages import get_package_share_directory
    path = os.path.join(get_package_share_directory(package), 'config', file)
    with open(path) as f:
        return yaml.safe_load(f)[node]['ros__parameters']


@pytest.fixture(scope='session')
def simulator_params():
    """Return the simulator's parameters: the installed YAML over its robot's YAML values."""
    from puma_sim_bridge.robots import robot_defaults
    params = _installed_parameters('puma_sim_bridge', 'simulator.yaml', 'puma_sim')
    return {**robot_defaults(params.get('robot', 'at2')), **params}


@pytest.fixture(scope='session')
def controller_params():
    """Return the installed controller YAML as a dict of parameters."""
    return _installed_parameters('tde_fuzzy_controller', 'controller.yaml',
                                 'tde_fuzzy_controller')


_LAWS = ('tdc', 'tde_ivf', 'tde_tsm', 'tde_fuzzy', 'pid', 'ctc')


@pytest.fixture(scope='session')
def protocol_run():
    """
    Return a function law -> the 20 s protocol run in lockstep (cached for the session).

    Each law runs once, simulator and controller composed in one process (the harness's
    default: faster; test_composed.py holds it equal to separate processes to the bit) on
    a ROS_DOMAIN_ID of its own; every system test that needs that run shares it.
    """
    from tde_experiments.harness import run_closed_loop
    cache = {}

    def run(law: str):
        if law not in cache:
            # domain_id None: ClosedLoop reserves a free ROS_DOMAIN_ID machine-wide.
            cache[law] = run_closed_loop(law, 20.0, wall_timeout=400.0)
        return cache[law]
    return run


@pytest.fixture(scope='session')
def run_experiment(tmp_path_factory):
    """
    Return a function (name, laws, scenario) -> the folder of an ``experiment`` run.

    The ``experiment`` executable's main, 1 s of the protocol per law, into a temporary
    folder named ``name``; the run must succeed and leave one results folder.
    """
    from tde_experiments.experiment import main

    def run(name: str, laws, scenario: str) -> str:
        out = tmp_path_factory.mktemp(name)
        assert main(['--laws', ','.join(laws), '--scenarios', scenario, '--duration', '1.0',
                     '--out', str(out)]) == 0
        (folder,) = glob.glob(os.path.join(out, '*'))
        return folder
    return run
