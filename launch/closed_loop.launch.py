"""Launch zipline_sim in lockstep with the example brake_controller on simulated time.

Every launch argument is checked first, in an OpaqueFunction (slide_sim.ros.launch_args): a
bad one (``rider_mass:=abc``) fails the launch with the reason before any node starts, so no
simulator is left running without its controller. The launch ends when the simulator ends
(its duration, the arrival, or an error): the controller has nothing left to control, and
launch would otherwise wait for Ctrl-C. A simulator that fails (any exit status but 0) fails
the launch: launch reports the exception and exits 1.
"""

import os

from ament_index_python.packages import get_package_share_directory
from launch.actions import DeclareLaunchArgument, EmitEvent, OpaqueFunction, RegisterEventHandler
from launch.event_handlers import OnProcessExit
from launch.events import Shutdown
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

from launch import LaunchDescription
from slide_sim.core.params import ParameterError
from slide_sim.ros import launch_args

ARGUMENTS = ('params_file', 'rider_mass')


def _nodes(context):
    """Check every argument, then (only then) create the nodes."""
    given = {name: LaunchConfiguration(name).perform(context) for name in ARGUMENTS}
    try:
        args = launch_args.closed_loop(given)
    except ParameterError as exc:
        raise RuntimeError(f'closed_loop.launch.py: {exc}; no node was started') from None
    sim = Node(package='slide_sim', executable='zipline_sim', name='zipline_sim',
               output='screen',
               parameters=[args['params_file'], {'sim.time_mode': 'lockstep',
                                                 'sim.lockstep_timeout': 10.0}])
    # rider_mass is passed as the float it was checked as: launch_ros would read the text
    # `90` as YAML, the integer 90, which rclpy refuses for the double rider.mass.
    controller = Node(package='slide_sim', executable='brake_controller',
                      name='brake_controller', output='screen',
                      parameters=[{'use_sim_time': True, 'rider.mass': args['rider_mass']}])
    def sim_ended(event, context):
        # A failed simulator fails the launch (exit status 1), so that a script sees it.
        why = launch_args.simulator_failed('zipline_sim', event.returncode)
        if why is not None:
            raise RuntimeError(f'closed_loop.launch.py: {why}')
        return [EmitEvent(event=Shutdown(reason='zipline_sim ended'))]

    return [sim, controller,
            RegisterEventHandler(OnProcessExit(target_action=sim, on_exit=sim_ended))]


def generate_launch_description():
    # The controller-braked line: its brake zone is the example controller's, and no passive
    # arrest device brakes the rider before the controller can (config/zipline.yaml has one).
    default = os.path.join(get_package_share_directory('slide_sim'), 'config',
                           'zipline_controlled.yaml')
    return LaunchDescription([
        DeclareLaunchArgument('params_file', default_value=default,
                              description='zipline_sim params file'),
        DeclareLaunchArgument('rider_mass', default_value='85.0',
                              description='moving mass the controller is told, kg'),
        OpaqueFunction(function=_nodes),
    ])
