"""The in-process closed loop (model + core + planner, no ROS) and what it is used to show."""

import numpy as np
import pytest

from tde_experiments.in_process import Command, PERIOD_NS, run_in_process
from tde_fuzzy_controller.core.joint_trajectory import NS, TrajectoryPoint

OUT = TrajectoryPoint([0.5, 0.8, -0.2], 3 * NS)
BACK = TrajectoryPoint([0.0, 0.0, 0.0], 3 * NS)


def test_a_move_is_followed_and_ends_at_its_point():
    run = run_in_process('tde_fuzzy', 4.0, [Command(250 * PERIOD_NS, [OUT])])
    np.testing.assert_allclose(run.position_desired[-1], [0.5, 0.8, -0.2], atol=1e-12)
    assert np.abs(run.position_desired - run.position_true).max() < 1e-3
    assert run.t[0] == 0.0 and run.t[-1] == pytest.approx(4.0)


@pytest.mark.parametrize('law', ['tde_fuzzy', 'tde_tsm'])
def test_preempting_a_move_at_random_times_stays_stable(law):
    """
    A second motion replaces the first at 12 random steps of its way (3 kg, kp 120).

    Guards the replacement path (planned from the current desired state) against a
    divergence seen twice over DDS with earlier code (elbow 85 mrad, torques at the limits).
    """
    rng = np.random.default_rng(11)
    for at in rng.integers(300, 1700, 12):
        commands = [Command(250 * PERIOD_NS, [OUT]), Command(int(at) * PERIOD_NS, [BACK])]
        run = run_in_process(law, 7.5, commands, kp=[120.0] * 3)
        worst = np.abs(run.position_desired - run.position_true).max()
        assert worst < 2e-3, (law, int(at), worst)
        assert run.saturated_steps == 0, (law, int(at))
        np.testing.assert_allclose(run.position_desired[-1], 0.0, atol=1e-12)


@pytest.mark.node   # the preset's controller YAML is read from the installed share
def test_a_preset_robot_runs_from_its_initial_position_and_mismatched_joints_are_refused():
    from tde_experiments.harness import controller_param_files
    from tde_experiments.in_process import (controller_values, run_parameters,
                                            simulated_robot, simulator_values)
    from tde_experiments.params_file import read_params_file
    from puma_sim_bridge.robots import robot_defaults
    sim = simulator_values({'robot': 'kuka_iiwa', **robot_defaults('kuka_iiwa')})
    robot = simulated_robot(sim)
    preset = read_params_file(controller_param_files('kuka_iiwa')[1])
    values = controller_values({**preset, 'law': 'tdc', 'reference': 'hold'})
    run = run_parameters(values, 0.1, robot=robot)
    assert run.position_true.shape == (51, 7)
    # Held where the preset starts (its initial position is not zero).
    q0 = np.array(robot.values['initial_positions'])
    assert np.abs(q0).max() > 0.1
    assert np.abs(run.position_true - q0).max() < 1e-3
    with pytest.raises(ValueError, match="the controller's joints waist, shoulder, elbow are "
                                         "not the robot's lbr_iiwa_joint_1"):
        run_parameters(controller_values({'law': 'tdc'}), 0.1, robot=robot)
