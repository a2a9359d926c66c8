"""
The simulator's C hot path gives the closed loop's every bit (puma_sim_bridge.native).

Whole runs of the paper's protocol in process, once with the extension and once with the
pure-Python code, must be equal array for array: the README's tables are reproduced to the
last digit.  The unit tier runs the sources without a build (no extension), so this module
is of the node tier; puma_sim_bridge's test_native.py checks that the build has it.
"""

import dataclasses
from pathlib import Path

import numpy as np
import pytest
import yaml

from puma_sim_bridge import native
from puma_sim_bridge.model import RobotParams
from tde_experiments.in_process import run_protocol

# The comparison needs the colcon build (the extension): the node tier, not the unit tier.
pytestmark = pytest.mark.node

CONFIG = Path(__file__).resolve().parents[1] / 'config' / 'experiment.yaml'


def _actuator_scenario():
    with open(CONFIG) as f:
        return yaml.safe_load(f)['scenarios']['actuator']


CASES = {
    'tdc': ('tdc', {}),
    'tde_ivf': ('tde_ivf', {}),
    'tde_tsm': ('tde_tsm', {}),
    'tde_fuzzy': ('tde_fuzzy', {}),
    'friction_off': ('tde_fuzzy', {'friction_enabled': False}),
    'payload_0': ('tdc', {'payload_mass': 0.0}),
    # Two-mass joints (the C friction solve inside _compliant3), with the whole actuator.
    'actuator': ('tde_fuzzy', None),
    # The rigid C substep behind the actuator's delay and lag.
    'current_loop': ('tdc', {'current_loop_bandwidth': 500.0, 'transport_delay': 0.001}),
}


def _arrays(run):
    return {f.name: getattr(run, f.name) for f in dataclasses.fields(run)}


@pytest.mark.parametrize('name', sorted(CASES))
def test_the_c_path_runs_the_protocol_bit_for_bit(monkeypatch, name):
    law, overrides = CASES[name]
    params = RobotParams(**(_actuator_scenario() if overrides is None else overrides))
    fast = _arrays(run_protocol(law, params))
    monkeypatch.setattr(native, 'enabled', False)
    slow = _arrays(run_protocol(law, params))
    assert fast.keys() == slow.keys()
    for key, value in fast.items():
        if isinstance(value, np.ndarray):
            assert value.shape == slow[key].shape, key
            assert np.array_equal(value, slow[key]), key
            # np.array_equal takes -0.0 for 0.0: the bits as well.
            assert value.tobytes() == slow[key].tobytes(), key
        else:
            assert value == slow[key], key
