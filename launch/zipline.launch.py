"""Launch zipline_sim with a params file (default: the shipped config/zipline.yaml)."""

import os

from ament_index_python.packages import get_package_share_directory
from launch.actions import DeclareLaunchArgument
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

from launch import LaunchDescription


def generate_launch_description():
    default = os.path.join(get_package_share_directory('slide_sim'), 'config', 'zipline.yaml')
    return LaunchDescription([
        DeclareLaunchArgument('params_file', default_value=default,
                              description='zipline_sim params file'),
        Node(package='slide_sim', executable='zipline_sim', name='zipline_sim', output='screen',
             parameters=[LaunchConfiguration('params_file')]),
    ])
