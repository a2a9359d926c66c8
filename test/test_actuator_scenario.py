"""
System test: the ``actuator`` scenario over DDS, and the in-process loop that sweeps it.

TDE-TSM and TDE-Fuzzy, 1 s of the protocol each, recorded by the ``experiment`` executable:
the simulator's options reach the model (a compliant joint: the rotor and the link apart;
the encoder reads the rotor), the report gives the new measures, and the in-process loop
(``tde_experiments.in_process.run_protocol``, which ``benchmarks/actuator_sweep.py`` uses)
gives the same torques and positions as the lockstep run over DDS, bit for bit.
"""

import json
import math
import os

import numpy as np
import pytest

from tde_experiments.experiment import load_config

LAWS = ('tde_tsm', 'tde_fuzzy')
RES = 2.0 * math.pi / (8192 * 120)


@pytest.fixture(scope='module')
def results(run_experiment):
    return run_experiment('actuator', LAWS, 'actuator')


def test_the_actuator_reaches_the_model_and_the_report(results):
    from tde_experiments.bags.reader import crop, read_bag
    scenario = load_config()['scenarios']['actuator']
    summary = json.load(open(os.path.join(results, 'actuator', 'summary.json')))
    assert summary['chatter_band_hz'] == 50.0
    for law in LAWS:
        run = crop(read_bag(os.path.join(results, 'actuator', law)), 1.0)
        assert run.n == 501 and run.run_config['simulator']['joint_stiffness'] == \
            scenario['joint_stiffness']
        # Two-mass joints: the rotor winds up against the links (gravity alone: g / k).
        wind_up = np.abs(run.q_motor_true - run.q_true).max(axis=0)
        assert np.all(wind_up > 1e-5), wind_up
        # The encoder reads the rotor, noise and all: within half a count and 5 sigma.
        reading = np.abs(run.q - run.q_motor_true).max()
        assert reading <= RES / 2 + 5 * scenario['encoder_noise']
        assert np.abs(run.q - run.q_true).max() > RES   # not the link
    for entry in summary['runs']:
        for values in entry['joints'].values():
            for key in ('effort_hf_rms', 'tde_error_rms', 'tde_error_measured_rms',
                        'max_true_error_deg'):
                assert values[key] is not None and values[key] >= 0.0, key


def test_in_process_loop_is_the_dds_run_bit_for_bit(results):
    from puma_sim_bridge.model import RobotParams
    from tde_experiments.bags.reader import crop, read_bag
    from tde_experiments.in_process import run_protocol
    scenario = load_config()['scenarios']['actuator']
    for law in LAWS:
        run = crop(read_bag(os.path.join(results, 'actuator', law)), 1.0)
        inline = run_protocol(law, RobotParams(**scenario), duration=1.0)
        np.testing.assert_array_equal(inline.effort, run.effort)
        np.testing.assert_array_equal(inline.q, run.q)
        np.testing.assert_array_equal(inline.q_true, run.q_true)
        np.testing.assert_array_equal(inline.s, run.s)
