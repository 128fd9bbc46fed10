"""Launch zipline_sim with a params file (default: the shipped config/zipline.yaml).

The params file is checked first, in an OpaqueFunction: a missing or unreadable file fails
the launch with the reason before the node starts; a simulator that fails later (any exit
status but 0) fails the launch too (launch reports the exception and exits 1).
"""

import os

from ament_index_python.packages import get_package_share_directory
from launch.actions import DeclareLaunchArgument, OpaqueFunction, RegisterEventHandler
from launch.event_handlers import OnProcessExit
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

from launch import LaunchDescription
from slide_sim.core.params import ParameterError
from slide_sim.ros import launch_args


def _nodes(context):
    try:
        path = launch_args.params_file(LaunchConfiguration('params_file').perform(context))
    except ParameterError as exc:
        raise RuntimeError(f'zipline.launch.py: {exc}; no node was started') from None
    sim = Node(package='slide_sim', executable='zipline_sim', name='zipline_sim',
               output='screen', parameters=[path])

    def sim_ended(event, context):
        why = launch_args.simulator_failed('zipline_sim', event.returncode)
        if why is not None:  # a failed simulator fails the launch (exit status 1)
            raise RuntimeError(f'zipline.launch.py: {why}')

    return [sim, RegisterEventHandler(OnProcessExit(target_action=sim, on_exit=sim_ended))]


def generate_launch_description():
    default = os.path.join(get_package_share_directory('slide_sim'), 'config', 'zipline.yaml')
    return LaunchDescription([
        DeclareLaunchArgument('params_file', default_value=default,
                              description='zipline_sim params file'),
        OpaqueFunction(function=_nodes),
    ])
