"""The simulator never imports the controller or the tooling (fresh-interpreter import)."""

import pytest
from tde_ros_utils.package_imports import import_all_without


@pytest.mark.node  # the whole package includes the node: rclpy and the built messages
def test_simulator_imports_neither_the_controller_nor_the_tooling():
    assert import_all_without('puma_sim_bridge',
                              ('tde_fuzzy_controller', 'tde_experiments')) > 1


def test_model_friction_and_stepper_are_ros_free():
    for module in ('puma_sim_bridge.model', 'puma_sim_bridge.friction',
                   'puma_sim_bridge.stepper'):
        import_all_without(module, ('rclpy', 'tde_msgs', 'tde_ros_utils', 'tde_fuzzy_controller'))
