"""The shared package imports none of the packages that use it."""

import pytest
from tde_ros_utils.package_imports import import_all_without

# Tier (README, Tests): needs ROS, the package's spin and testing modules import rclpy.
pytestmark = pytest.mark.node


def test_shared_code_imports_no_project_package():
    assert import_all_without('tde_ros_utils', ('tde_fuzzy_controller', 'puma_sim_bridge',
                                                'tde_experiments', 'tde_msgs')) >= 3


def test_the_schema_interpreter_needs_no_ros():
    import_all_without('tde_ros_utils.parameter_schema', ('rclpy', 'rcl_interfaces'))
