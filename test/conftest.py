"""Shared fixtures of the system tests: the workspace must be built and sourced."""

import os

import pytest
import yaml


def unique_domain_id(offset: int = 0) -> int:
    """Return a ROS_DOMAIN_ID for this test process (kept inside 0..101, not 0)."""
    return 1 + (os.getpid() * 7 + offset) % 100


@pytest.fixture(scope='session')
def simulator_params():
    """Return the installed simulator YAML as a dict of parameters."""
    from ament_index_python.packages import get_package_share_directory
    path = os.path.join(get_package_share_directory('puma_sim_bridge'), 'config',
                        'simulator.yaml')
    with open(path) as f:
        return yaml.safe_load(f)['puma_sim']['ros__parameters']


@pytest.fixture(scope='session')
def controller_params():
    """Return the installed controller YAML as a dict of parameters."""
    from ament_index_python.packages import get_package_share_directory
    path = os.path.join(get_package_share_directory('tde_fuzzy_controller'), 'config',
                        'controller.yaml')
    with open(path) as f:
        return yaml.safe_load(f)['tde_fuzzy_controller']['ros__parameters']
