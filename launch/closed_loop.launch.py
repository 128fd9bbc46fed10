"""Launch zipline_sim in lockstep with the example brake_controller on simulated time."""

import os

from ament_index_python.packages import get_package_share_directory
from launch.actions import DeclareLaunchArgument
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

from launch import LaunchDescription


def generate_launch_description():
    default = os.path.join(get_package_share_directory('slide_sim'), 'config', 'zipline.yaml')
    params_file = LaunchConfiguration('params_file')
    return LaunchDescription([
        DeclareLaunchArgument('params_file', default_value=default,
                              description='zipline_sim params file'),
        DeclareLaunchArgument('rider_mass', default_value='85.0',
                              description='moving mass the controller is told, kg'),
        Node(package='slide_sim', executable='zipline_sim', name='zipline_sim', output='screen',
             parameters=[params_file, {'sim.time_mode': 'lockstep',
                                       'sim.lockstep_timeout': 10.0}]),
        Node(package='slide_sim', executable='brake_controller', name='brake_controller',
             output='screen',
             parameters=[{'use_sim_time': True,
                          'rider.mass': LaunchConfiguration('rider_mass')}]),
    ])
