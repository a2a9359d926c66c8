"""
The dependency rule of the controller package, checked by importing.

Every module of a layer is imported with the modules it must not need made unimportable
(in a fresh interpreter):

- the whole package: never the simulator, the tooling, PyBullet, matplotlib or rosbags, so
  that it installs on a real arm without them;
- the fuzzy system and the core: numpy only, no ROS at all, no YAML.
"""

import pytest
from tde_ros_utils.package_imports import import_all_without

NOT_ON_A_ROBOT = ('puma_sim_bridge', 'tde_experiments', 'pybullet', 'pybullet_utils',
                  'pybullet_data', 'matplotlib', 'rosbags', 'skfuzzy')
ROS = ('rclpy', 'rcl_interfaces', 'std_msgs', 'sensor_msgs', 'std_srvs', 'tde_msgs',
       'trajectory_msgs', 'builtin_interfaces', 'ament_index_python', 'tde_ros_utils',
       'yaml')


@pytest.mark.parametrize('layer, forbidden', [
    # The whole package includes the node: rclpy and the built messages (tier node).
    pytest.param('tde_fuzzy_controller', NOT_ON_A_ROBOT, marks=pytest.mark.node),
    ('tde_fuzzy_controller.core', NOT_ON_A_ROBOT + ROS),
    ('tde_fuzzy_controller.fuzzy', NOT_ON_A_ROBOT + ROS),
])
def test_layer_imports_nothing_it_must_not(layer, forbidden):
    assert import_all_without(layer, forbidden) > 1
