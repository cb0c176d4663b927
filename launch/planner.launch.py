"""The planner alone, for a robot stack: ``ros2 launch sepso_planner planner.launch.py``.

Arguments:
  namespace       namespace of the node and its relative topics (default: none)
  params_file     a planner parameters YAML (default: the shipped config/planner.yaml)
  use_sim_time    take time from /clock (default false)
  autostart       configure and activate at once; false leaves it to a lifecycle manager (default true)
  obstacles_topic, start_topic, goal_topic
                  remappings of the inputs (defaults obstacles, start, goal; goal_pose for RViz's tool)
  plan_topic      remapping of the output path (default plan)
"""

import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

TOPICS = ('obstacles', 'start', 'goal', 'plan')


def generate_launch_description():
    shipped = os.path.join(get_package_share_directory('sepso_planner'), 'config', 'planner.yaml')
    arguments = [
        DeclareLaunchArgument('namespace', default_value='', description='namespace of the node and its topics'),
        DeclareLaunchArgument('params_file', default_value=shipped, description='planner parameters YAML'),
        DeclareLaunchArgument('use_sim_time', default_value='false', description='take time from /clock'),
        DeclareLaunchArgument('autostart', default_value='true',
                              description='configure and activate at once (false: a lifecycle manager does)'),
    ] + [DeclareLaunchArgument(f'{topic}_topic', default_value=topic, description=f'remapping of {topic}')
         for topic in TOPICS]
    planner = Node(
        package='sepso_planner', executable='planner', name='planner', namespace=LaunchConfiguration('namespace'),
        output='screen',
        parameters=[LaunchConfiguration('params_file'),
                    {'use_sim_time': LaunchConfiguration('use_sim_time'), 'autostart': LaunchConfiguration('autostart')}],
        remappings=[(topic, LaunchConfiguration(f'{topic}_topic')) for topic in TOPICS],
    )
    return LaunchDescription(arguments + [planner])
