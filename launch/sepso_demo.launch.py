"""Sim and planner on a real ROS 2 Jazzy install: ``ros2 launch sepso_planner sepso_demo.launch.py``.

Mirrors ``demo`` (sepso_planner/demo/cli.py): the paper scenario in lockstep,
one second of motion per frame, the shipped config/{sim,planner}.yaml, and
config/paper.yaml on top for the planner (the paper's point robot, no prediction).
Arguments: scenario (default paper), lockstep (default true), device (default auto).
"""

import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node


def generate_launch_description():
    config = os.path.join(get_package_share_directory('sepso_planner'), 'config')
    scenario = LaunchConfiguration('scenario')
    lockstep = LaunchConfiguration('lockstep')
    device = LaunchConfiguration('device')
    return LaunchDescription([
        DeclareLaunchArgument('scenario', default_value='paper'),
        DeclareLaunchArgument('lockstep', default_value='true'),
        DeclareLaunchArgument('device', default_value='auto'),
        Node(package='sepso_planner', executable='sim', name='sim', output='screen',
             parameters=[os.path.join(config, 'sim.yaml'),
                         {'scenario': scenario, 'lockstep': lockstep, 'time_scale': 10.0}]),
        Node(package='sepso_planner', executable='planner', name='planner', output='screen',
             parameters=[os.path.join(config, 'planner.yaml'), os.path.join(config, 'paper.yaml'),
                         {'device': device}]),
    ])
