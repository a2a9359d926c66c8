"""The simulated AT2 alone, e.g. to drive it from another controller."""

import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node


def generate_launch_description():
    """Launch puma_sim with config/simulator.yaml."""
    simulator_yaml = os.path.join(
        get_package_share_directory('puma_sim_bridge'), 'config', 'simulator.yaml')
    return LaunchDescription([
        DeclareLaunchArgument('mode', default_value='lockstep',
                              description='lockstep or realtime.'),
        Node(package='puma_sim_bridge', executable='sim', name='puma_sim', output='screen',
             parameters=[simulator_yaml, {'mode': LaunchConfiguration('mode')}]),
    ])
